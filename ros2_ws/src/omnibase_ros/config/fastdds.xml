<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS defaults for omnibase's nodes (rmw_fastrtps_cpp, the Jazzy default middleware):
    export FASTRTPS_DEFAULT_PROFILES_FILE=$(ros2 pkg prefix omnibase_ros)/share/omnibase_ros/config/fastdds.xml
  (env.sh sets it unless it is set already).

  A reliable writer's heartbeat every 0.1 s instead of Fast DDS's 3 s: readers acknowledge on
  heartbeats, and repair a lost sample only after one.  With 3 s, a node that waits for its last
  messages to be acknowledged before it exits (replay at the end of a bag, the controller's zero
  torque on shutdown) waited 2.6 s every time, and a sample lost on a loaded machine came up to 3 s
  late.  Every ROS QoS policy still comes from the nodes.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <data_writer profile_name="omnibase_default_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
