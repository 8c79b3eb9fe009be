# Strafe while spinning: straight lines in the fixed frame while the chassis turns at a constant
# rate, out along odom x and back along odom y. Only a holonomic base can do this; the controller
# needs the pose (G(q)^T, eq. 3) to turn the fixed-frame velocity into wheel rates. 6 s of sim time.
description: Straight lines in odom (0.3 m/s) while spinning at 1.5 rad/s, then at -1.5 rad/s.
frame: odom
segments:
  - {duration: 2.5, linear: [0.3, 0.0], angular: 1.5}
  - {duration: 0.5}
  - {duration: 2.5, linear: [0.0, 0.3], angular: -1.5}
  - {duration: 0.5}
