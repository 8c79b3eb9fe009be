<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>omnibase_bag</name>
  <version>0.1.0</version>
  <description>MCAP recorder in rosbag2's format, replay and analysis of omnibase runs.</description>
  <maintainer email="dev@omnibase.invalid">omnibase developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>omnibase_model</exec_depend>
  <exec_depend>omnibase_msgs</exec_depend>
  <exec_depend>omnibase_ros</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <!-- mcap, mcap-ros2-support, rosbags and foxglove-sdk (live_view) come from requirements/python.txt (pip) -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
