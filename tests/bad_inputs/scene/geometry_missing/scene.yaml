mechanism: i4
geometry: nowhere.yaml
