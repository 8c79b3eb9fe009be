"""The omnibase simulator: the port-Hamiltonian model of ``omnibase_model`` on the ROS graph.

- :mod:`omnibase_sim.simulator_node`: the node (``ros2 run omnibase_sim simulator``): wiring to the graph.
- :mod:`omnibase_sim.physics_loop`: the physics thread without ROS: pacing, pause and step, lockstep waits.
- :mod:`omnibase_sim.simulation`: ROS-free fixed-step simulation with held inputs, sim time, energy, and the
  driver's watchdog (coast or brake while no torque command is held).
- :mod:`omnibase_sim.joint_state_sensor`: joint states as a driver reports them: encoder counts, noise, delay, drops.
- :mod:`omnibase_sim.gaussian_noise`: seeded normal deviates from IEEE basic operations (the noise's).
- :mod:`omnibase_sim.pacing`: deadlines against the monotonic clock, wake-ups of several steps, catch-up,
  late-step counting.
- :mod:`omnibase_sim.input_checks`: the boundary checks of incoming torques (WheelTorqueCommand or
  Float64MultiArray) and wrenches.
- :mod:`omnibase_sim.messages`: the outgoing messages of a snapshot, packed as CDR bytes; the torque commands read.
- :mod:`omnibase_sim.description`: the URDF (``robot_description``) and wheel joints from E and the parameters.
- :mod:`omnibase_sim.simulator_parameters`: the parameter table (``config/simulator.yaml`` lists it).
- :mod:`omnibase_sim.diagnostics`: the real-time factor and late steps of each report.
"""
