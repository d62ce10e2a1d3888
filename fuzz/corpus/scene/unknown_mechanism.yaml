mechanism: nope
unknown: 1
