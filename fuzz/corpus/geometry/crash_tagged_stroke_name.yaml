mechanism: i4
parameters: {L: 1.0, L: -2}
fixed: [r_pinion]
free: [L]
strokes: {q2: [0, 0.3], !q2: [~, 0.4], q3: [1, 0], q4: [.nan, 1]}
