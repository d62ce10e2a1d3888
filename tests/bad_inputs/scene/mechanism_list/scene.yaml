mechanism: [i4]
