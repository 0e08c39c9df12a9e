# a pick-and-place hop: lift, traverse, set down; coordinates in mm, with a
# few values written with their own units to show that strings may carry one
format: nurbs-waypoints/1
name: pick_place
units: mm
points:
  - [450, -200, 150]
  - [450, -200, 220]
  - [470, -120, 300]
  - ["0.5 m", 0, 320]
  - [470, 120, 300]
  - [450, 200, 220]
  - [450, 200, "15 cm"]
