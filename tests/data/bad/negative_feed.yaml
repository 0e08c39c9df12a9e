units: mm
points:
  - [0, 0, 0]
  - {p: [100, 0, 0], feed: -100mm/s}
  - [100, 100, 0]
