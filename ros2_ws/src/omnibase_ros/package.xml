<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>omnibase_ros</name>
  <version>0.1.0</version>
  <description>ROS plumbing shared by the omnibase nodes: declared, validated parameters, the node entry point with clean shutdown, message conversions.</description>
  <maintainer email="dev@omnibase.invalid">omnibase developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>omnibase_model</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>std_msgs</test_depend>
  <test_depend>std_srvs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
