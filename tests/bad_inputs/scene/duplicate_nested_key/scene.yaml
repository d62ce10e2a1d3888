mechanism: i4
render:
  noise_sd: 1.0
  seed: 3
  noise_sd: 0.0
