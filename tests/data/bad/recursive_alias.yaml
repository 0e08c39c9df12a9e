points: &p [[0, 0, 0], *p]
