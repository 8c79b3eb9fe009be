"""ROS plumbing shared by the omnibase nodes.

- :mod:`omnibase_ros.contract`: the topic, frame and joint names the nodes agree on (no ROS).
- :mod:`omnibase_ros.physical_parameters`: the base's physical parameters as declared parameters,
  one table for the simulator and the controller.
- :mod:`omnibase_ros.realtime`: SCHED_FIFO for a physics thread, a node's threads or the
  middleware's.
- :mod:`omnibase_ros.parameters`: parameters declared once from a table of specs, with
  descriptors (description, range, read-only) and a validating set-parameters callback.
- :mod:`omnibase_ros.entry_point`: ``main()`` for a node: clean shutdown on SIGINT/SIGTERM with
  a last action (a zero command, a finalized file) and a one-line error instead of a traceback;
  ``shutdown_trigger`` for a node's own threads to end it.
- :mod:`omnibase_ros.cdr`: the CDR layout of fixed-size messages as one ``struct`` each (the
  simulator and the controller publish bytes they pack themselves).
- :mod:`omnibase_ros.transforms`: URDF joints read from text, their transforms, and the
  TFMessage of a planar base and its joints as CDR bytes (simulator and live view).
- :mod:`omnibase_ros.conversions`: yaw quaternions, stamps, finite-array checks.
- :mod:`omnibase_ros.spinning`: spin until a condition holds; call an idempotent service again
  when a request or its response is lost.
- :mod:`omnibase_ros.processes`: start installed executables as `ros2 run` does, each in its
  own process group, and stop the whole group.
"""
