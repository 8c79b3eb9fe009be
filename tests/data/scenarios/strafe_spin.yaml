# CI bag: fixed-frame velocities while the chassis spins, so the controller needs the pose (G(q)^T,
# eq. 3); two legs and a stop. 3.5 s of sim time.
description: Straight legs in odom (0.3 m/s) while spinning at 1.5 and then -1.0 rad/s, then stop.
frame: odom
segments:
  - {duration: 1.5, linear: [0.3, 0.0], angular: 1.5}
  - {duration: 1.5, linear: [0.0, -0.3], angular: -1.0}
  - {duration: 0.5}
