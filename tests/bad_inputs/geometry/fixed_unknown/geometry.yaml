mechanism: i4
fixed: [H, Q]
