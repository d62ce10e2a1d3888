mechanism: i4
measurement: direct
noise_scales: [1, -2]
