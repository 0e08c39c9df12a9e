# expect: joint 2: field 'alpha'
format: nurbs-robot/1
name: bad
convention: standard
joints:
  - {type: revolute, a: 0, alpha: 90deg, d: 0.1, limits: [-180deg, 180deg]}
  - {type: revolute, a: 300mm, alpha: 90 degs, d: 0, limits: [-180deg, 180deg]}
home: [0, 0]
