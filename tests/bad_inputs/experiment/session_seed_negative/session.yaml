mechanism: i4
seed: -7
