<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypenamespace="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mm_bag</name>
  <version>0.1.0</version>
  <description>Recorded MCAP inspection, CSV export and playback in the manner of ros2 bag</description>
  <maintainer email="maintainers@mm-control.invalid">mm_control maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>mm_common</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>mcap</exec_depend>
  <exec_depend>mcap_ros2</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>rosbags</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
