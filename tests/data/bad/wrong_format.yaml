format: nurbs-curve/1
points: [[0, 0, 0], [1, 0, 0], [2, 1, 0]]
