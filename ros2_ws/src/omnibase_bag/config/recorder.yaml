# Parameters of `ros2 run omnibase_bag recorder` (omnibase_bag/recorder_node.py declares them, with
# ranges).  All are read-only: they are fixed when the recorder starts.
#   ros2 run omnibase_bag recorder --ros-args --params-file $(ros2 pkg prefix omnibase_bag)/share/omnibase_bag/config/recorder.yaml
/**/recorder:
  ros__parameters:
    # Bag directory to create; empty: rosbag2_YYYY_MM_DD-HH_MM_SS in the working directory.
    output: ''
    # Topics to record, separated by spaces or commas; relative names resolve in the namespace.
    topics: /clock cmd_vel joint_states odom energy rolling_forces wheel_torque_cmd controller_state disturbance
    # Record every topic but hidden ones instead (ignores topics).
    all_topics: false
    # Wall time (s) between looks for new topics.
    discovery_period: 0.2
    # History depth of each subscription (messages): absorbs bursts while the recorder is busy.
    queue_depth: 10000
    # MCAP chunk size (bytes).
    chunk_size: 1048576
    # Wall time (s) after which an open chunk is written anyway (what a SIGKILL may lose).
    max_chunk_duration: 0.5
    # Chunk compression: none, zstd or lz4 (rosbag2's default is none).
    compression: none
    # SCHED_FIFO priority of the middleware threads receiving the messages (0: normal scheduling).
    thread_priority: 20
    # Log times follow /clock when true.
    use_sim_time: false
