# expect: joint 1 (prismatic): missing field 'limits'
format: nurbs-robot/1
name: bad
convention: standard
joints:
  - {type: prismatic, a: 0, alpha: 0, theta: 0}
home: [0.1]
