# An I4 that differs from the nominal by millimetres: the combinations identified
# by the proposed method in Table I of Renaud et al. 2004 (L, H - D, S - q02/2 and
# S - (q04 - q03)/2), with H, S and q03 kept at their nominal values.
mechanism: i4
parameters:
  L: 0.9949
  D: 0.0703
  q02: 1.3886
  q04: 1.3890
