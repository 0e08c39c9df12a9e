# expect: joint 2: field 'home'
format: nurbs-robot/1
name: bad
convention: standard
joints:
  - {type: revolute, a: 0, alpha: 90deg, d: 0.1, limits: [-180deg, 180deg]}
  - {type: prismatic, a: 0, alpha: 0, theta: 0, limits: [0, 300mm]}
home: [0, 400mm]
