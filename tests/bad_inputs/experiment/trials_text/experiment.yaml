mechanism: i4
measurement: direct
trials: many
