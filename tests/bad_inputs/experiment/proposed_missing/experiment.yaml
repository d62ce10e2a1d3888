mechanism: i4
measurement: direct
methods: [ikm]
proposed: jacobian
