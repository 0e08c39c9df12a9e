units: mm
points:
  - [0, 0, 0]
  - {p: [100, 0, 0], dwell: 0s}
  - [100, 100, 0]
