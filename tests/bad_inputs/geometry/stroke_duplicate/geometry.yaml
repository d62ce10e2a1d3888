mechanism: i4
strokes:
  q1: [0, 1]
  q1: [0, 2]
  q2: [~, ~]
  q3: [~, ~]
  q4: [~, ~]
