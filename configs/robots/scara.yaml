# A generic SCARA (values CHOSEN, typical of a 650 mm SCARA): two horizontal
# revolute links, a prismatic quill moving down (alpha2 = 180 deg turns its
# axis), and a spindle joint. The tool point is a dispensing nozzle 30 mm off
# the spindle axis, so the spindle joint helps to place it (4 joints for a
# 3-D position task).
format: nurbs-robot/1
name: scara
convention: standard
joints:
  - {type: revolute,  a: 350mm, alpha: 0,      d: 400mm, limits: [-150deg, 150deg], vmax: 300deg/s, amax: 1200deg/s^2}
  - {type: revolute,  a: 300mm, alpha: 180deg, d: 0,     limits: [-145deg, 145deg], vmax: 400deg/s, amax: 1600deg/s^2}
  - {type: prismatic, a: 0,     alpha: 0,      theta: 0, limits: [0, 300mm],        vmax: 1m/s,     amax: 5m/s^2}
  - {type: revolute,  a: 0,     alpha: 0,      d: 50mm,  limits: [-360deg, 360deg], vmax: 600deg/s, amax: 2400deg/s^2}
base: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
tool: {xyz: [30mm, 0, 80mm], rpy: [0, 0, 0]}
home: [0, 60deg, 100mm, 0]
# The orientation it controls when a job commands one: the yaw about the
# base z. Position-only IK stays the default until then.
task: [x, y, z, yaw]
