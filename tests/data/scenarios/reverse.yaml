# CI bag: a fast reversal that the acceleration limits shape, then a stop. 3 s of sim time.
description: 0.6 m/s forward, then 0.6 m/s backward (base_link), then stop.
frame: base_link
segments:
  - {duration: 1.0, linear: [0.6, 0.0]}
  - {duration: 1.2, linear: [-0.6, 0.0]}
  - {duration: 0.8}
