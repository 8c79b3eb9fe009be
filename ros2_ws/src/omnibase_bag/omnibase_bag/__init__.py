"""Recording, replay and analysis of omnibase runs in rosbag2's MCAP format.

Executables (``ros2 run omnibase_bag ...``)
    ``recorder`` (:mod:`.recorder_node`), ``replay`` (:mod:`.replay`), ``analyze`` (:mod:`.analyze`),
    ``repair`` (:mod:`.repair`), ``live_view`` (:mod:`.live_view`, a Foxglove WebSocket server),
    ``identify`` (:mod:`.identify_cli`); ``python -m omnibase_bag.live_layout FILE`` writes the
    Foxglove layout.  The CI bags of ``tests/data`` are recorded by
    ``python -m omnibase_bringup.regenerate``.

ROS-free modules
    :mod:`.definitions` (schema text as rosbag2 builds it), :mod:`.offered_qos` (offered QoS profiles),
    :mod:`.metadata` (``metadata.yaml`` and the ``rosbag2`` record), :mod:`.writer` (the bag
    writer), :mod:`.reader` (checked reading, salvage), :mod:`.series`, :mod:`.metrics`,
    :mod:`.run_figures`, :mod:`.offline` (replay through the model and the control law),
    :mod:`.run_parameters`, :mod:`.errors`, :mod:`.live_frames` (/tf derived from odom and joint
    states).

ROS plumbing
    :mod:`.background` (writer thread), :mod:`.rclpy_qos`, :mod:`.message_types`,
    :mod:`.topic_follower` (raw polled subscriptions to topics as they appear: recorder and live view).
"""
