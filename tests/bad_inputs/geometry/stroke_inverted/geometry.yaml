mechanism: i4
strokes:
  q1: [0.3, 0.0]
  q2: [~, ~]
  q3: [~, ~]
  q4: [~, ~]
