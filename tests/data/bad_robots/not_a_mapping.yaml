# expect: not a mapping
- type: revolute
- type: prismatic
