# expect: joint 3: field 'limits'
format: nurbs-robot/1
name: bad
convention: standard
joints:
  - {type: revolute, a: 0, alpha: 90deg, d: 0.1, limits: [-180deg, 180deg]}
  - {type: revolute, a: 0.3, alpha: 0, d: 0, limits: [-180deg, 180deg]}
  - {type: revolute, a: 0.2, alpha: 0, d: 0, limits: [90deg, -90deg]}
home: [0, 0, 0]
