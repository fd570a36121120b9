<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypenamespace="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mm_bringup</name>
  <version>0.1.0</version>
  <description>Scenario runner, MCAP recorder, composition and evaluation for the mm_control stack</description>
  <maintainer email="maintainers@mm-control.invalid">mm_control maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>mm_common</exec_depend>
  <exec_depend>mm_sim_bridge</exec_depend>
  <exec_depend>mm_platform_ctrl</exec_depend>
  <exec_depend>mm_arm_ctrl</exec_depend>
  <exec_depend>mm_coordinator</exec_depend>
  <exec_depend>mm_cart_pushing</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>mcap</exec_depend>
  <exec_depend>mcap_ros2</exec_depend>
  <exec_depend>rosbags</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>rclpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
