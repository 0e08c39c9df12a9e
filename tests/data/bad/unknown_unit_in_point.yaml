units: mm
points: [[0, 0, 0], [1 parsec, 0, 0], [2, 1, 0]]
