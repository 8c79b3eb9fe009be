<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS defaults that `replay` loads for itself (omnibase_ros.qos.use_fast_heartbeats) unless
  FASTRTPS_DEFAULT_PROFILES_FILE is set: a reliable writer's heartbeat every 0.1 s instead of 3 s.
  Readers acknowledge on heartbeats: with 3 s the replay waited 2.6 s after the last message of
  every bag for its acknowledgements.  Not for every node: set for the whole suite, the simulator's
  heartbeats replayed a stopped controller's backlog of states and clocks to it the moment it went
  on, and its torque saturated (tests/test_controller_faults.py).  Every ROS QoS policy still comes
  from the nodes.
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
