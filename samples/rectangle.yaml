# a 100 x 200 mm rectangle in a horizontal plane, taught by its four corners
# and the first one again; with --corners blend (configs/jobs/rectangle.yaml)
# each corner becomes a curvature-continuous blend passing 1 mm from it
format: nurbs-waypoints/1
name: rectangle
units: mm
points:
  - [400, -50, 300]
  - [500, -50, 300]
  - [500, 150, 300]
  - [400, 150, 300]
  - [400, -50, 300]
