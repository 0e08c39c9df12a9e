# The seed paper's experiment (section 4): eleven demonstrating points in the
# workspace of the 4-DOF arm of configs/robots/ffsr4.yaml. The paper's own
# points are not in its text; these are chosen so that, at the constant
# feed of 500 mm/s and T = 2 ms, the chord error goes over 2 um along one
# tight bend (radius of curvature below 62.5 mm), as in its Fig. 7.
format: nurbs-waypoints/1
units: mm
points:
  - [742, 0, 144]
  - [720, 60, 180]
  - [680, 130, 230]
  - [620, 180, 280]
  - [560, 200, 320]
  - [500, 170, 350]
  - [480, 110, 340]
  - [515, 75, 320]
  - [580, 40, 300]
  - [640, -60, 260]
  - [660, -180, 220]
