# expect: no joints
format: nurbs-robot/1
name: empty
convention: standard
joints: []
home: []
