# Parameters of `ros2 run omnibase_control controller` (the table in
# omnibase_control/controller_parameters.py; `ros2 param describe` shows ranges). Use with
#   ros2 run omnibase_control controller --ros-args --params-file <share>/omnibase_control/config/controller.yaml
#
# Default gains, for the model's default base (BaseParameters: r = 0.040 m, L = 0.130 m,
# m_b = 11 kg, I_b = 0.18 kg m^2, J_r = 3e-4 kg m^2, b = 0).
# In wheel coordinates the base is J_w dOmega_r/dt = tau with J_w = (E M^-1 E^T)^-1, whose modes
# are (omnibase_control/gain_design.py):
#   translation (x and y): J_t   = 2 r^2 M11 / 3     = 0.01203 kg m^2  (M11 = m_b + 3 J_r/(2 r^2) = 11.28 kg)
#   rotation:              J_phi = r^2 M33 / (3 L^2) = 0.00598 kg m^2  (M33 = I_b + 3 J_r L^2/r^2 = 0.1895 kg m^2)
# With equal gains on the wheels each mode is (J + K_D) s^2 + K_P s + K_I = 0 (for theta~):
#   K_D = 0.002 adds 17 % (translation) / 33 % (rotation) of inertia: enough for the D term of
#                the paper to act, small enough that the noisy differentiated rate stays harmless.
#   K_I = 8.75, K_P = 0.7 put the translation poles at -24.9 +- 1.2j (omega_n = 25 rad/s,
#                zeta = 1.00, critically damped) and the rotation poles at -72.6 and -15.1
#                (zeta = 1.32, overdamped): no oscillatory mode. The PI zero at -K_I/K_P = -12.5
#                gives an unsaturated velocity step about 9 % overshoot and 0.2 s settling (2 %).
#   200 Hz sampling: omega_n dt = 0.12 (rotation fast pole 0.36); the sampled loop's spectral
#                radius is 0.91 (translation) / 0.93 (rotation), 0.84 / 0.87 at 100 Hz (the
#                simulator's default rate, which sets the period in lockstep). Below about 78 Hz the
#                rotation mode of the sampled loop is unstable with these gains: the node says so
#                at start (omnibase_control/gain_design.py, sampled_spectral_radius).
# Limits are those of a small base of this size: 1 N m per wheel gives about 3 m/s^2 of
# acceleration; 25 rad/s at the wheel is 1 m/s of rim speed.
/**/controller:
  ros__parameters:
    lockstep: false                # true: each answer waits for its odom and stamped cmd_vel (LOCKSTEP protocol)
    control_rate: 200.0            # Hz expected of joint_states (one step each, dt from their stamps)
    lockstep_timeout: 2.0          # s, wall time to wait for the stamped cmd_vel / odom of a joint state
    cmd_vel_type: auto             # auto | twist | twist_stamped; auto follows the publishers and logs it
    command_frame: base_link       # base_link (chassis velocity, REP 105) | odom (fixed-frame velocity)
    frame_prefix: ''
    wheel_joints: [wheel_1_joint, wheel_2_joint, wheel_3_joint]  # joint_states names of wheels 1, 2, 3 (after frame_prefix)
    publish_odom: false            # true: odom (and, with publish_odom_tf, /tf) from the wheels; no odom subscription
    odom_source: position          # position (wheel angles; velocities if the joint states have none) | velocity
    publish_odom_tf: false
    pose_covariance_diagonal: [0.001, 0.001, 0.001, 0.001, 0.001, 0.01]   # of the published odom
    twist_covariance_diagonal: [0.001, 0.001, 0.001, 0.001, 0.001, 0.01]
    torque_output: wheel_torque_cmd  # wheel_torque_cmd (stamped) | float64_array (ros2_control effort commands)
    torque_topic: ''               # empty: wheel_torque_cmd, or effort_controller/commands for float64_array
    cmd_vel_timeout: 0.5           # s; then the reference is zero (braking); older stamped commands are dropped
    joint_state_timeout: 0.25      # s without joint_states: one zero torque command, then no output
    max_joint_rate: 200.0          # rad/s; joint states reporting a faster wheel are refused
    kp: [0.7, 0.7, 0.7]            # N m s/rad, wheels 1, 2, 3 (or one value)
    ki: [8.75, 8.75, 8.75]         # N m/rad
    kd: [0.002, 0.002, 0.002]      # N m s^2/rad
    derivative_time_constant: 0.005  # s, low-pass of the D term (derivative on the measurement)
    thread_priority: 40            # SCHED_FIFO of the executor and DDS threads (0: normal scheduling)
    anti_windup: true              # hold the integral while a wheel saturates
    max_wheel_torque: 1.0          # N m
    max_linear_velocity: 1.0       # m/s (planar speed, direction kept)
    max_angular_velocity: 3.0      # rad/s
    max_linear_acceleration: 2.0   # m/s^2
    max_angular_acceleration: 8.0  # rad/s^2
    max_wheel_speed: 25.0          # rad/s; all three wheel references scale together
    reject_linear_velocity: 10.0   # m/s; faster commands are ignored with a warning
    reject_angular_velocity: 30.0  # rad/s
    # physical parameters (read-only; the simulator's values)
    wheel_radius: 0.04
    base_radius: 0.13
    base_mass: 11.0
    base_inertia: 0.18
    wheel_inertia: 0.0003
    wheel_friction: 0.0
    first_wheel_angle: -0.5235987755982988  # rad, wheel 1 from the chassis x axis (the paper: -30 degrees)
    wheel_axis_directions: [1.0, 1.0, 1.0]  # +1: a positive joint rate drives the chassis counter-clockwise
