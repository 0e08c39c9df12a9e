# The 4-DOF manipulator of the free-floating space robot (FFSR) used to verify
# the algorithm in Zou, Guo & Hamimid, "A Novel Robot Trajectory Planning
# Algorithm Based on NURBS Velocity Adaptive Interpolation" (section 4, Fig. 4-5).
#
# The paper's D-H table (its Table 1) is not in its text, so the values below
# are CHOSEN, NOT THE PAPER'S: a plausible 4R arm on the platform, with a yaw
# joint at the base and three pitch joints, links of a few hundred mm, and
# joint speed/acceleration limits that allow the paper's 500 mm/s feed.
format: nurbs-robot/1
name: ffsr4
convention: standard
joints:
  - {type: revolute, a: 0,     alpha: 90deg, d: 250mm, offset: 0, limits: [-170deg, 170deg], vmax: 90deg/s, amax: 720deg/s^2}
  - {type: revolute, a: 450mm, alpha: 0,     d: 0,     offset: 0, limits: [-150deg, 150deg], vmax: 90deg/s, amax: 720deg/s^2}
  - {type: revolute, a: 400mm, alpha: 0,     d: 0,     offset: 0, limits: [-150deg, 150deg], vmax: 120deg/s, amax: 960deg/s^2}
  - {type: revolute, a: 200mm, alpha: 0,     d: 0,     offset: 0, limits: [-150deg, 150deg], vmax: 120deg/s, amax: 960deg/s^2}
base: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
# The tool point (the pneumatic nozzle) is at the end of the last link.
tool: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
# Elbow bent, wrist pitched: far from the stretched and the on-axis singularities.
home: [0, 45deg, -90deg, 0]
# The orientation it controls when a job commands one: the pitch of the
# planar chain (joints 2-4). Position-only IK stays the default until then.
task: [x, y, z, pitch]
