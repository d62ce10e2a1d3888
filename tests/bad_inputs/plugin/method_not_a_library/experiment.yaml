mechanism: i4
measurement: direct
methods: [ikm, bad]
proposed: ikm
