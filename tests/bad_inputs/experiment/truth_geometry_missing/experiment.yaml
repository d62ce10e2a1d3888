mechanism: i4
measurement: direct
truth:
  geometry: nowhere.yaml
