mechanism: i4
measurement: direct
noise_scaled: rods
