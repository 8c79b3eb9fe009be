# A 0.5 m square in the fixed frame, driven without turning: the holonomic base translates along
# each edge with its heading held (no yaw command). 10 s of sim time.
description: 0.5 m square in odom at 0.25 m/s without turning, with a short stop at each corner.
frame: odom
segments:
  - {duration: 2.0, linear: [0.25, 0.0]}
  - {duration: 0.5}
  - {duration: 2.0, linear: [0.0, 0.25]}
  - {duration: 0.5}
  - {duration: 2.0, linear: [-0.25, 0.0]}
  - {duration: 0.5}
  - {duration: 2.0, linear: [0.0, -0.25]}
  - {duration: 0.5}
