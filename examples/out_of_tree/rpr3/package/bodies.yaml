# The 3-RPR's bodies, drawn by pmcal's realism presets: a base plate under the plane of
# motion, a pivot housing at each base joint A_i, a platform triangle under the joints
# B_i (the plane of motion is z = 0) and the board's post. The legs run in z = 0, so
# everything under it (z < 0) or within a joint housing keeps out of their way.
bodies:
  - {name: base_plate, frame: base, shape: box, size: [1.2, 1.0, 0.02], position: [0.0, 0.125, -0.05], albedo: 90}
  - {name: pivot_1, frame: rod_a, rod: 0, shape: cylinder, diameter: 0.06, length: 0.05, position: [0.0, 0.0, -0.01], albedo: 160}
  - {name: pivot_2, frame: rod_a, rod: 1, shape: cylinder, diameter: 0.06, length: 0.05, position: [0.0, 0.0, -0.01], albedo: 160}
  - {name: pivot_3, frame: rod_a, rod: 2, shape: cylinder, diameter: 0.06, length: 0.05, position: [0.0, 0.0, -0.01], albedo: 160}
  - {name: platform, frame: end_effector, shape: box, size: [0.26, 0.3, 0.01], position: [-0.03, 0.0, -0.02], albedo: 140}
  - {name: post, frame: end_effector, shape: cylinder, diameter: 0.02, length: 0.04, position: [0.0, 0.0, 0.02], albedo: 130}
