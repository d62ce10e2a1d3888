# A render scene of the I4 at its reference pose (pmcal render): for the outputs cases.
mechanism: i4
