mechanism: i4
render: {seed: -7}
