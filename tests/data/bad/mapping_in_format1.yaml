format: nurbs-waypoints/1
units: mm
points:
  - [0, 0, 0]
  - {p: [100, 0, 0], stop: true}
  - [100, 100, 0]
