"""ROS 2 helpers shared by the nodes (the only part of mm_common that imports rclpy)."""
