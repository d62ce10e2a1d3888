mechanism: i4
joints:
  - [0, 0, 0, 0]
  - [0, 0]
