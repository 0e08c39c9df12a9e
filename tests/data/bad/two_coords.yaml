units: mm
points:
  - [0, 0, 0]
  - [1, 0]
  - [2, 1, 0]
