mechanism: i4
methods: [ikm, nope]
trials: 1500000000
noise_scales: [-1, .inf]
