mechanism: i4
measurement: direct
image_threads: 100000
