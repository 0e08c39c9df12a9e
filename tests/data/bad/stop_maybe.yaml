format: nurbs-waypoints/2
units: mm
points:
  - [0, 0, 0]
  - {p: [100, 0, 0], stop: maybe}
  - [100, 100, 0]
