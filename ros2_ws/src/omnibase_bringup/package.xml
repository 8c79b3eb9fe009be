<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>omnibase_bringup</name>
  <version>0.1.0</version>
  <description>Bring-up of the omnibase nodes: the launch file, the nodes in one process (suite), the demo and the regeneration of the CI bags, on one orchestration of a closed-loop run.</description>
  <maintainer email="dev@omnibase.invalid">omnibase developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>omnibase_model</exec_depend>
  <exec_depend>omnibase_ros</exec_depend>
  <exec_depend>omnibase_sim</exec_depend>
  <exec_depend>omnibase_control</exec_depend>
  <exec_depend>omnibase_bag</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
