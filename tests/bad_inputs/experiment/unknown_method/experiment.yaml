mechanism: i4
measurement: direct
methods: [ikm, nope]
proposed: ikm
