# Franka Emika Panda (7 revolute joints), modified (Craig) D-H parameters as
# published by Franka Emika, "Robot and interface specifications",
# frankaemika.github.io/docs/control_parameters.html (the kinematics table
# and "Limits for Panda"): d1 = 333 mm, d3 = 316 mm, a4 = 82.5 mm,
# a5 = -82.5 mm, d5 = 384 mm, a7 = 88 mm, alpha = 0, -90, 90, 90, -90, 90, 90
# deg for rows 1-7, and the flange 107 mm along z7. Joint limits, maximum
# joint speeds, accelerations and jerks from the same "Limits for Panda"
# table (the jerks only bound the approach move; the path has no joint jerk
# limit). The same model as roboticstoolbox-python's
# models.DH.Panda (RevoluteMDH rows), without its 103 mm hand offset.
format: nurbs-robot/1
name: panda
convention: modified
joints:
  - {name: panda_joint1, type: revolute, a: 0,       alpha: 0,      d: 333mm, limits: [-2.8973, 2.8973],  vmax: 2.1750, amax: 15, jmax: 7500}
  - {name: panda_joint2, type: revolute, a: 0,       alpha: -90deg, d: 0,     limits: [-1.7628, 1.7628],  vmax: 2.1750, amax: 7.5, jmax: 3750}
  - {name: panda_joint3, type: revolute, a: 0,       alpha: 90deg,  d: 316mm, limits: [-2.8973, 2.8973],  vmax: 2.1750, amax: 10, jmax: 5000}
  - {name: panda_joint4, type: revolute, a: 82.5mm,  alpha: 90deg,  d: 0,     limits: [-3.0718, -0.0698], vmax: 2.1750, amax: 12.5, jmax: 6250}
  - {name: panda_joint5, type: revolute, a: -82.5mm, alpha: -90deg, d: 384mm, limits: [-2.8973, 2.8973],  vmax: 2.6100, amax: 15, jmax: 7500}
  - {name: panda_joint6, type: revolute, a: 0,       alpha: 90deg,  d: 0,     limits: [-0.0175, 3.7525],  vmax: 2.6100, amax: 20, jmax: 10000}
  - {name: panda_joint7, type: revolute, a: 88mm,    alpha: 90deg,  d: 0,     limits: [-2.8973, 2.8973],  vmax: 2.6100, amax: 20, jmax: 10000}
base: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
# The tool point is the flange centre, 107 mm along joint 7's axis.
tool: {xyz: [0, 0, 107mm], rpy: [0, 0, 0]}
# Franka's "ready" pose (franka_ros move_to_start): elbow bent, flange down.
home: [0, -45deg, 0, -135deg, 0, 90deg, 45deg]
# The full pose; the seventh joint leaves a one-dimensional self-motion that
# the IK criterion resolves.
task: [x, y, z, roll, pitch, yaw]
