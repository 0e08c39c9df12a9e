# Universal Robots UR5, standard D-H parameters as published by Universal
# Robots ("DH parameters for calculations of kinematics and dynamics",
# universal-robots.com, UR5 row): d1 = 89.159 mm, a2 = -425 mm,
# a3 = -392.25 mm, d4 = 109.15 mm, d5 = 94.65 mm, d6 = 82.3 mm,
# alpha1 = alpha4 = 90 deg, alpha5 = -90 deg. Joint range +-360 deg and
# speed 180 deg/s from the UR5 data sheet; the accelerations are CHOSEN.
# The joint names are UR's (ur_description, ur_robot_driver), which its
# ROS 2 controllers expect in a JointTrajectory.
format: nurbs-robot/1
name: ur5
convention: standard
joints:
  - {name: shoulder_pan_joint,  type: revolute, a: 0,         alpha: 90deg,  d: 89.159mm, offset: 0, limits: [-360deg, 360deg], vmax: 180deg/s, amax: 400deg/s^2}
  - {name: shoulder_lift_joint, type: revolute, a: -425mm,    alpha: 0,      d: 0,        offset: 0, limits: [-360deg, 360deg], vmax: 180deg/s, amax: 400deg/s^2}
  - {name: elbow_joint,         type: revolute, a: -392.25mm, alpha: 0,      d: 0,        offset: 0, limits: [-360deg, 360deg], vmax: 180deg/s, amax: 400deg/s^2}
  - {name: wrist_1_joint,       type: revolute, a: 0,         alpha: 90deg,  d: 109.15mm, offset: 0, limits: [-360deg, 360deg], vmax: 180deg/s, amax: 800deg/s^2}
  - {name: wrist_2_joint,       type: revolute, a: 0,         alpha: -90deg, d: 94.65mm,  offset: 0, limits: [-360deg, 360deg], vmax: 180deg/s, amax: 800deg/s^2}
  - {name: wrist_3_joint,       type: revolute, a: 0,         alpha: 0,      d: 82.3mm,   offset: 0, limits: [-360deg, 360deg], vmax: 180deg/s, amax: 800deg/s^2}
base: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
# The tool point is the flange (frame 6) origin.
tool: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
home: [0, -90deg, 90deg, -90deg, -90deg, 0]
