# Parameters of the nodes that recorded this bag, by
# python -m omnibase_bringup.regenerate strafe_spin.yaml
/**/controller:
  ros__parameters:
    anti_windup: true
    base_inertia: 0.18
    base_mass: 11.0
    base_radius: 0.13
    cmd_vel_timeout: 0.5
    cmd_vel_type: twist_stamped
    command_frame: base_link
    control_rate: 200.0
    derivative_time_constant: 0.005
    frame_prefix: ''
    joint_state_timeout: 0.25
    kd:
    - 0.002
    - 0.002
    - 0.002
    ki:
    - 8.75
    - 8.75
    - 8.75
    kp:
    - 0.7
    - 0.7
    - 0.7
    lockstep: true
    lockstep_timeout: 2.0
    max_angular_acceleration: 8.0
    max_angular_velocity: 3.0
    max_joint_rate: 200.0
    max_linear_acceleration: 2.0
    max_linear_velocity: 1.0
    max_wheel_speed: 25.0
    max_wheel_torque: 1.0
    reject_angular_velocity: 30.0
    reject_linear_velocity: 10.0
    start_type_description_service: true
    thread_priority: 40
    use_sim_time: false
    wheel_friction: 0.0
    wheel_inertia: 0.0003
    wheel_radius: 0.04
/**/scenario_player:
  ros__parameters:
    exit_when_done: true
    frame_prefix: ''
    lockstep: true
    rate: 100.0
    scenario: ../scenarios/strafe_spin.yaml
    stamped: true
    start_time: 0.0
    start_type_description_service: true
    use_sim_time: false
/**/simulator:
  ros__parameters:
    base_inertia: 0.18
    base_mass: 11.0
    base_radius: 0.13
    clock_period_steps: 1
    command_timeout: 0.1
    diagnostics_period: 10.0
    disturbance_duration: 0.1
    frame_prefix: ''
    initial_x: 0.0
    initial_y: 0.0
    initial_yaw: 0.0
    lockstep: true
    lockstep_timeout: 2.0
    max_disturbance_force: 1000.0
    max_disturbance_torque: 100.0
    max_reset_position: 1000000.0
    max_reset_speed: 100.0
    max_reset_yaw_rate: 100.0
    max_wheel_torque: 2.0
    physics_rate: 1000
    pose_covariance_diagonal:
    - 0.001
    - 0.001
    - 0.001
    - 0.001
    - 0.001
    - 0.01
    publish_rate: 100
    publish_tf: true
    publish_wheel_tf: true
    real_time_factor: 1.0
    start_paused: true
    start_type_description_service: true
    steps_per_wakeup: 10
    thread_priority: 50
    twist_covariance_diagonal:
    - 0.001
    - 0.001
    - 0.001
    - 0.001
    - 0.001
    - 0.01
    use_sim_time: false
    wheel_friction: 0.0
    wheel_inertia: 0.0003
    wheel_radius: 0.04
