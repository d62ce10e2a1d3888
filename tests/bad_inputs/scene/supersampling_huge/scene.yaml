mechanism: i4
render: {supersampling: 100}
