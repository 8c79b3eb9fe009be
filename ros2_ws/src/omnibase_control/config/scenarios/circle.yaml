# One circle of radius 0.5 m: chassis-frame forward speed 0.5 m/s and yaw rate 1.0 rad/s
# (radius v / w), held for one period 2 pi / 1.0 = 6.283 s, then a stop. 6.8 s of sim time.
description: One counter-clockwise circle of radius 0.5 m (0.5 m/s, 1.0 rad/s, base_link), then stop.
frame: base_link
segments:
  - {duration: 6.283, linear: [0.5, 0.0], angular: 1.0}
  - {duration: 0.5}
