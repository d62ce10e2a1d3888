robot: i4
