mechanism: i4
measurement: telepathy
