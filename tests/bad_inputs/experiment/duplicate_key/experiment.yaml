mechanism: i4
measurement: direct
trials: 10
seed: 3
trials: 20
