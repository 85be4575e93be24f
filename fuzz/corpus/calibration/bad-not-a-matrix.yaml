camera_matrix: [1, 2, 3]
