# expect: joint 1: field 'd'
format: nurbs-robot/1
name: bad
convention: standard
joints:
  - {type: revolute, a: 0, alpha: 90deg, d: 90deg, limits: [-180deg, 180deg]}
home: [0]
