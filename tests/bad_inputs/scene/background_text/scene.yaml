mechanism: i4
render: {background: grey}
