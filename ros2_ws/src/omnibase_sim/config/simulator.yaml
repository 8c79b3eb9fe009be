# Parameters of the omnibase simulator (ros2 run omnibase_sim simulator), every one with its default.
#   ./omnibase.sh run omnibase_sim simulator --ros-args --params-file ros2_ws/src/omnibase_sim/config/simulator.yaml
# "read-only": fixed after start (ros2 param set refuses it). The others may change at run time.
# The key /**/simulator applies the file to a node named simulator in any namespace (robot1/simulator).
/**/simulator:
  ros__parameters:
    # --- physical parameters (omnibase_model.BaseParameters), SI units, read-only
    wheel_radius: 0.04        # r, wheel radius (m), 0.001-1
    base_radius: 0.13         # L, distance from the centre of mass to each wheel (m), 0.001-10
    base_mass: 11.0           # m_b, chassis mass (kg), 0.001-10000
    base_inertia: 0.18        # I_b, chassis yaw inertia (kg m^2), 1e-6-10000
    wheel_inertia: 0.0003     # J_r, spin inertia of each wheel (kg m^2), 1e-9-100
    wheel_friction: 0.0       # b, viscous axle friction (N m s/rad), 0-100; the wheel feels -b Omega_r
    first_wheel_angle: -0.5235987755982988  # rad, wheel 1 from the chassis x axis (the paper: -30 degrees);
                              # wheels 2 and 3 sit 120 and 240 degrees further counter-clockwise
    wheel_axis_directions: [1.0, 1.0, 1.0]  # +1: a positive joint rate drives the chassis counter-clockwise
                              # (the paper), -1: that joint's axis points the other way

    # --- start state, read-only (the reset service moves the base later)
    initial_x: 0.0            # m, odom frame
    initial_y: 0.0            # m, odom frame
    initial_yaw: 0.0          # rad, odom frame, in [-pi, pi]

    # --- rates and pacing
    physics_rate: 1000        # integer Hz, read-only: dt = 1 / physics_rate of sim time, always
    publish_rate: 100         # integer Hz of sim time for odom, joint_states, energy, rolling_forces, /tf;
                              # must divide physics_rate; in lockstep it is the control period
    clock_period_steps: 1     # /clock every this many physics steps and with every state message;
                              # 1 = every step; physics_rate / publish_rate = once per state message
                              # (every node on sim time wakes for each /clock)
    real_time_factor: 1.0     # sim seconds per wall second, 0 or 0.001-1000; 0 = as fast as possible; late steps are
                              # caught up in whole steps and counted, never by stretching dt
    steps_per_wakeup: 10      # 1-100 physics steps per wake-up of the paced physics thread (torque
                              # commands are taken once per wake-up): fewer wake-ups cost less CPU;
                              # sim time leads the wall clock by at most steps_per_wakeup - 1 steps
    thread_priority: 50       # read-only; SCHED_FIFO priority (1-99) of the physics thread while
                              # real_time_factor > 0 (as ros2_control's controller_manager); 0 = normal
                              # scheduling; needs CAP_SYS_NICE or an rtprio limit, else one log line
    start_paused: false       # read-only; start paused, then use the resume or step service;
                              # the first state (t = 0) goes out on resume
    lockstep: false           # read-only; after each control period wait for the wheel_torque_cmd
                              # whose header.stamp is that period's sim time (repeatable closed loops);
                              # the first state (t = 0) goes out once joint_states has a subscriber
                              # and wheel_torque_cmd a publisher
    lockstep_timeout: 2.0     # wall s to wait for that command; then logged, and the held torque goes on

    # --- inputs
    torque_input: wheel_torque_cmd  # read-only; wheel_torque_cmd (omnibase_msgs/WheelTorqueCommand, stamped:
                              # lockstep needs it) or float64_array (std_msgs/Float64MultiArray, 3 torques
                              # in joint order, as ros2_control's JointGroupEffortController takes them)
    torque_topic: ""          # read-only; "" = wheel_torque_cmd, or effort_controller/commands for float64_array
    command_timeout: 0.1      # sim s a torque command is held; older, the watchdog acts (one warning)
    command_timeout_action: coast  # while no command is held (start, reset, timeout): coast = zero torque,
                              # brake = short-circuit damping -brake_damping Omega_r per wheel (dissipated,
                              # as the axle friction); the next command releases it
    brake_damping: 0.05       # N m s/rad per braked wheel, > 0, <= 100
    max_wheel_torque: 2.0     # N m, > 0, <= 1000; larger commands are clipped (and reported)
    # physical bounds of the other inputs: beyond them a message is dropped, a reset refused (logged)
    max_disturbance_force: 1000.0   # N, |F| of a disturbance wrench
    max_disturbance_torque: 100.0   # N m, |tau| of a disturbance wrench
    max_reset_position: 1000000.0   # m, |x| and |y| of a reset (|yaw| <= pi)
    max_reset_speed: 100.0          # m/s, |(v_x, v_y, v_z)| of a reset
    max_reset_yaw_rate: 100.0       # rad/s, |(omega_x, omega_y, omega_z)| of a reset
    disturbance_duration: 0.1 # sim s each WrenchStamped on `disturbance` acts for, from the next step
                              # (lockstep: the next control period); force.x, force.y, torque.z in
                              # the fixed frame (frame_id odom or empty); a new one replaces the last

    # --- frames and odometry
    frame_prefix: ""          # read-only; prepended to odom, base_link and the wheel joint names
    odom_topic: odom          # read-only; topic of the ground-truth odometry (ground_truth/odom when the
                              # controller publishes odom from the wheels)
    publish_tf: true          # read-only; odom -> base_link on /tf (when tf2_msgs is installed)
    publish_wheel_tf: true    # read-only; and base_link -> wheel_i_link (false: robot_state_publisher does it)
    pose_covariance_diagonal: [0.001, 0.001, 0.001, 0.001, 0.001, 0.01]   # x, y, z, roll, pitch, yaw
    twist_covariance_diagonal: [0.001, 0.001, 0.001, 0.001, 0.001, 0.01]  # vx, vy, vz, wx, wy, wz

    # --- simulated driver hardware on joint_states, read-only, all off by default (odom, energy,
    # rolling_forces and /tf stay exact and on time)
    encoder_resolution: 0     # counts per wheel revolution; 0 = exact; N: positions floor(theta / s) s,
                              # s = 2 pi / N, velocities the differences of consecutive positions over
                              # their stamp interval (0 at the first state and after a reset)
    joint_state_noise: 0.0    # rad/s, standard deviation of Gaussian noise on each velocity, 0-1000
    noise_seed: 0             # >= 0; seed of the noise and the drops (the same draws on every machine)
    joint_state_delay: 0.0    # sim s, 0-1, from a state's stamp to its publication (rounded up to whole
                              # publish periods); not with lockstep
    joint_state_drop: 0.0     # fraction in [0, 1) of joint_states not published; not with lockstep

    # --- diagnostics
    diagnostics_period: 10.0  # wall s, read-only; log line and /diagnostics: real-time factor, late steps
