format: nurbs-waypoints/2
units: mm
points:
  - [0, 0, 0]
  - {p: [100, 0, 0], dwell: 5mm}
  - [100, 100, 0]
