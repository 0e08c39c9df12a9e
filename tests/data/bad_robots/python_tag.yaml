# expect: tag
format: nurbs-robot/1
name: !!python/object/apply:os.system ["echo pwned"]
convention: standard
joints:
  - {type: revolute, a: 0, alpha: 90deg, d: 0.1, limits: [-180deg, 180deg]}
home: [0]
