# What `pmcal experiment` reports for the I4 (docs/experiments.md).
# The combinations the paper identified with the proposed method (Renaud et al. 2004,
# Table I): L, H - D, S - q02/2 and S - q04/2 + q03/2.
compared_combinations:
  - {L: 1}
  - {H: 1, D: -1}
  - {S: 1, q02: -0.5}
  - {S: 1, q04: -0.5, q03: 0.5}
# The paper's figures for its real I4, printed under the report's Tables II and III.
published:
  table_ii: "(paper, real robot: a priori 0.53, end-effector 0.46, legs 0.33, proposed 0.11 mm RMS)"
  table_iii: "(paper: 0.53 a priori, 0.52 end-effector, 0.50 legs, 0.53 proposed; repeatability 0.07)"
