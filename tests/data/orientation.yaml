units: mm
points:
  - [0, 0, 0]
  - {p: [100, 0, 0], rpy: [0, 90deg, 0]}
  - [100, 100, 0]
