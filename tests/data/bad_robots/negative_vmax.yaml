# expect: joint 1: field 'vmax'
format: nurbs-robot/1
name: bad
convention: standard
joints:
  - {type: revolute, a: 0, alpha: 90deg, d: 0.1, limits: [-180deg, 180deg], vmax: -10deg/s}
home: [0]
