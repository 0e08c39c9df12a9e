# expect: format
format: nurbs-robot/9
name: bad
convention: standard
joints:
  - {type: revolute, a: 0, alpha: 90deg, d: 0.1, limits: [-180deg, 180deg]}
home: [0]
