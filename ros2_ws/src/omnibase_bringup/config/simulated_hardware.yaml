# The simulator as a base with real sensors and a motor driver's watchdog: what
# `ros2 launch omnibase_bringup bringup.launch.py hardware:=true simulate_hardware:=true` and
# `./omnibase.sh demo --hardware-like` give it (on top of omnibase_sim's config/simulator.yaml).
# The wiring (array torques, the exact odometry on ground_truth/odom) comes from omnibase_bringup.hardware.
/**/simulator:
  ros__parameters:
    encoder_resolution: 4096     # counts per wheel revolution; velocities from count differences
    joint_state_noise: 0.01      # rad/s, Gaussian, on each wheel velocity
    noise_seed: 1                # the same noise on every run and machine
    joint_state_delay: 0.005     # s from a state's measurement to its publication (one period at 200 Hz)
    steps_per_wakeup: 1          # a driver applies a command within its 1 ms cycle (the default, 10, holds
                                 # commands up to 10 ms: with the 5 ms delay the wheel loops ring at 19 Hz)
    command_timeout_action: brake  # the driver's watchdog short-circuits the motors
    brake_damping: 0.05          # N m s/rad per wheel
