mechanism: i4
geometry: g.yaml
