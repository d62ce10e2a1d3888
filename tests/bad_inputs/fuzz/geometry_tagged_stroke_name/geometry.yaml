mechanism: i4
strokes: {q1: [0, 0.3], !q2: [-1, 0.4], q3: [0, 1], q4: [0, 1]}
