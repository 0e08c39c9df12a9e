# expect: joint 1: field 'vmax'
format: nurbs-robot/1
name: bad
convention: standard
joints:
  - {type: prismatic, a: 0, alpha: 0, theta: 0, limits: [0, 0.3], vmax: 90deg/s}
home: [0.1]
