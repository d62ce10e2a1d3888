mechanism: i4
render: {realism: workshop, bodies: b.yaml}
