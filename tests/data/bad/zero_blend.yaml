units: mm
points:
  - [0, 0, 0]
  - {p: [100, 0, 0], blend: 0}
  - [100, 100, 0]
