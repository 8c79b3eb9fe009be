<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>omnibase_sim</name>
  <version>0.1.0</version>
  <description>Simulator node: integrates the port-Hamiltonian dynamics of the omni base at a fixed rate and publishes joint states, odometry, energy, rolling forces and the clock.</description>
  <maintainer email="dev@omnibase.invalid">omnibase developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>omnibase_model</exec_depend>
  <exec_depend>omnibase_msgs</exec_depend>
  <exec_depend>omnibase_ros</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <!-- tf2_msgs is used when present (stock installs); the node runs without it -->
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
