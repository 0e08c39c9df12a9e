# expect: joint 2: field 'type'
format: nurbs-robot/1
name: bad
convention: standard
joints:
  - {type: revolute, a: 0, alpha: 90deg, d: 0.1, limits: [-180deg, 180deg]}
  - {type: spherical, a: 0.3, alpha: 0, d: 0, limits: [-180deg, 180deg]}
home: [0, 0]
