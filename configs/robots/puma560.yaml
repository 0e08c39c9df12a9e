# Unimation Puma 560, standard D-H parameters as published by P. Corke
# ("A search for consensus among model parameters reported for the PUMA 560
# robot", P. Corke and B. Armstrong-Helouvry, ICRA 1994; Robotics Toolbox
# puma560 model, d3 = 150.05 mm), with the shoulder frame at the base origin
# (no 672 mm pedestal), so that at q = 0 the wrist centre is at
# (452.1, -150.05, 431.8) mm. Joint limits: Wang & Chen, IEEE Trans. RA 7(4)
# 1991, as in the Robotics Toolbox. The speed and acceleration limits are
# CHOSEN (not published there): plausible values for this arm.
format: nurbs-robot/1
name: puma560
convention: standard
joints:
  - {type: revolute, a: 0,       alpha: 90deg,  d: 0,         limits: [-160deg, 160deg], vmax: 150deg/s, amax: 400deg/s^2}
  - {type: revolute, a: 431.8mm, alpha: 0,      d: 0,         limits: [-45deg, 225deg],  vmax: 150deg/s, amax: 400deg/s^2}
  - {type: revolute, a: 20.3mm,  alpha: -90deg, d: 150.05mm,  limits: [-225deg, 45deg],  vmax: 150deg/s, amax: 400deg/s^2}
  - {type: revolute, a: 0,       alpha: 90deg,  d: 431.8mm,   limits: [-110deg, 170deg], vmax: 300deg/s, amax: 800deg/s^2}
  - {type: revolute, a: 0,       alpha: -90deg, d: 0,         limits: [-100deg, 100deg], vmax: 300deg/s, amax: 800deg/s^2}
  - {type: revolute, a: 0,       alpha: 0,      d: 0,         limits: [-266deg, 266deg], vmax: 300deg/s, amax: 800deg/s^2}
# The tool point is the flange (frame 6) origin, i.e. the wrist centre.
tool: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
# Corke's nominal non-singular pose qn = [0, 45, 180, 0, 45, 0] deg, with
# joint 3 written as -180 deg (the same angle) to lie inside its limits.
home: [0, 45deg, -180deg, 0, 45deg, 0]
