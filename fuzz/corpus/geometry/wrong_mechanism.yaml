mechanism: gough
parameters: [1, 2]
