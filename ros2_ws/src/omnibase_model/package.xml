<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>omnibase_model</name>
  <version>0.1.0</version>
  <description>ROS-free model of a three-omni-wheel base: kinematics, four equivalent formulations of the dynamics, rolling forces, a passive integrator and the PID velocity law.</description>
  <maintainer email="dev@omnibase.invalid">omnibase developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-sympy</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
