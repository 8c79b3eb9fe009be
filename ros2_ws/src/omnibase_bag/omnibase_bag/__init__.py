"""Recording, replay and analysis of omnibase runs in rosbag2's MCAP format.

Executables (``ros2 run omnibase_bag ...``)
    ``recorder`` (:mod:`.recorder_node`), ``replay`` (:mod:`.replay`), ``analyze`` (:mod:`.analyze`),
    ``repair`` (:mod:`.repair`).  The CI bags of ``tests/data`` are recorded by
    ``python -m omnibase_bringup.regenerate``.

ROS-free modules
    :mod:`.definitions` (schema text as rosbag2 builds it), :mod:`.qos` (offered QoS profiles),
    :mod:`.metadata` (``metadata.yaml`` and the ``rosbag2`` record), :mod:`.writer` (the bag
    writer), :mod:`.reader` (checked reading, salvage), :mod:`.series`, :mod:`.metrics`,
    :mod:`.figures`, :mod:`.offline` (replay through the model and the control law),
    :mod:`.run_parameters`, :mod:`.errors`.

ROS plumbing
    :mod:`.background` (writer thread), :mod:`.ros_qos`, :mod:`.message_types`, :mod:`.scheduling`.
"""
