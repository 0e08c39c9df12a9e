units: mm
points:
  - [0, 0, 0]
