# Excitation for identifying the base (ros2 run omnibase_bag identify): every segment changes vx,
# vy and wz together, the chassis spins while it translates (the term m_b phidot x v that tells
# m_b from the wheel inertia), the yaw rate changes sign and size (I_b), and the fixed-frame
# segments turn the chassis-frame velocity while it spins. Within the controller's default limits:
# speed <= 0.6 m/s, yaw rate <= 3 rad/s, wheel rates <= 21 rad/s (limit 25). 16.6 s of sim time.
description: Identification run - translation in all directions while spinning at changing rates, then stop.
frame: base_link
segments:
  - {duration: 1.0, linear: [0.4, 0.0], angular: 0.5}
  - {duration: 1.0, linear: [0.0, 0.4], angular: 1.5}
  - {duration: 1.0, linear: [-0.3, 0.2], angular: -2.0}
  - {duration: 0.8, angular: 2.5}
  - {duration: 1.2, linear: [0.4, 0.0], angular: 2.0, frame: odom}
  - {duration: 1.2, linear: [0.0, -0.4], angular: -2.5, frame: odom}
  - {duration: 1.0, linear: [0.5, -0.3], angular: 1.0}
  - {duration: 0.6}
  - {duration: 1.5, linear: [-0.3, 0.3], angular: 3.0, frame: odom}
  - {duration: 1.0, linear: [0.2, 0.5], angular: -1.0}
  - {duration: 1.0, linear: [0.3, 0.3], angular: -2.0, frame: odom}
  - {duration: 1.0, linear: [-0.5, -0.2], angular: 2.0}
  - {duration: 0.8, linear: [0.0, -0.5], angular: -0.5}
  - {duration: 1.5, linear: [-0.4, 0.0], angular: 1.5, frame: odom}
  - {duration: 1.0, linear: [0.3, 0.0], angular: -3.0}
  - {duration: 1.0}
