# CI bag: a chassis-frame drive with a turn, then a stop (the PID brakes the base). 2.5 s of sim time.
description: Forward and sideways at 0.3 / 0.1 m/s turning at 0.5 rad/s (base_link), then stop.
frame: base_link
segments:
  - {duration: 1.5, linear: [0.3, 0.1], angular: 0.5}
  - {duration: 1.0}
