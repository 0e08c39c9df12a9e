# two straight runs meeting at a sharp 90 degree corner
format: nurbs-waypoints/1
units: mm
points:
  - [300, -150, 300]
  - [300, -50, 300]
  - [300, -5, 300]
  - [305, 0, 300]
  - [350, 0, 300]
  - [450, 0, 300]
