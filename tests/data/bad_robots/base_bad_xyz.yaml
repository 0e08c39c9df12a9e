# expect: base xyz
format: nurbs-robot/1
name: bad
convention: standard
joints:
  - {type: revolute, a: 0, alpha: 90deg, d: 0.1, limits: [-180deg, 180deg]}
base: {xyz: [0, 0], rpy: [0, 0, 0]}
home: [0]
