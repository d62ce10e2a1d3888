mechanism: i4
parameters:
  H:           0.4                      # m, half distance between the two actuator lines
  q02:         1.4232                   # m, encoder offset of actuator 2 (q01 = 0)
  q03:         0                        # m, encoder offset of actuator 3
  q04:         1.4208                   # m, encoder offset of actuator 4
  S:           0.08                     # m, half x-spacing of the platform joints B_i
  D:           0.0536                   # m, half y-spacing of the platform joints B_i
  L:           1.001                    # m, leg (rod) length
  r_pinion:    0.025                    # m, pinion radius: end-effector angle = T / r_pinion
  rod_radius:  0.008                    # m, radius of each parallelogram rod
  rod_spacing: 0.1                      # m, distance between the two rods of a leg, along x_B
fixed: [r_pinion, rod_radius, rod_spacing]
strokes:  # actuator strokes [lower, upper] in joint units (~: no limit); not identified
  q1: [~, ~]
  q2: [~, ~]
  q3: [~, ~]
  q4: [~, ~]
