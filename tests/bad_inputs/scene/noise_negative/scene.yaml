mechanism: i4
render: {noise_sd: -1}
