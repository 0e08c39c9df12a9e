# expect: field 'convention'
format: nurbs-robot/1
name: bad
convention: craig-ish
joints:
  - {type: revolute, a: 0, alpha: 90deg, d: 0.1, limits: [-180deg, 180deg]}
home: [0]
