mechanism: i4
joints:
  - [0, .nan, 0, 0]
