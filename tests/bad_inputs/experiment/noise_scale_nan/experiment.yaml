mechanism: i4
measurement: direct
noise_scales: [.nan]
