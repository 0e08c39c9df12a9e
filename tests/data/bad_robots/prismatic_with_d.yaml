# expect: joint 1 (prismatic): field 'd'
format: nurbs-robot/1
name: bad
convention: standard
joints:
  - {type: prismatic, a: 0, alpha: 0, d: 0.1, limits: [0, 0.3]}
home: [0.1]
