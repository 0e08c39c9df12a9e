# A UR5 weld seam: a gentle S on the table, 500 mm along y, 15 mm of rise (format 2, mm).
# The torch points down, tilted 20 deg from the vertical (rpy of the first waypoint,
# R = Rz(yaw) Ry(pitch) Rx(roll)); configs/jobs/ur5_weld_seam.yaml holds that angle
# to the seam all along it (orientation tangent).
format: nurbs-waypoints/2
units: mm
points:
  - {p: [-450.000, -250.000, 215.000], rpy: [160deg, 0deg, 90deg]}
  - [-426.489, -200.000, 214.266]
  - [-411.958, -150.000, 212.135]
  - [-411.958, -100.000, 208.817]
  - [-426.489, -50.000, 204.635]
  - [-450.000, 0.000, 200.000]
  - [-473.511, 50.000, 195.365]
  - [-488.042, 100.000, 191.183]
  - [-488.042, 150.000, 187.865]
  - [-473.511, 200.000, 185.734]
  - [-450.000, 250.000, 185.000]
