"""What the images should be: the analytic ray cast of eq. 7, the independent pyrender render, and their cache."""
