mechanism: i4
seed: 1
seed: 2
