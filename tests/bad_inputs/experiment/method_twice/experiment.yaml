mechanism: i4
measurement: direct
methods: [ikm, ikm]
proposed: ikm
