# The H4's bodies, drawn by the realism presets (docs/rendering.md): four vertical
# actuator columns, their carriages, a joint block at each leg's platform end, the
# platform plate and the board's mast. From the nominal geometry (actuator axes at
# x = -+0.4, y = -+0.3; rod spacing 0.08 along x_B, rod 2i at -0.04). The columns stand
# outboard of the axes and the carriages wrap them, so the rods, which leave A_i inward
# and down, clear both; the blocks and the plate lie under the joints B_i.
bodies:
  - {name: column_1, frame: base, shape: box, size: [0.04, 0.06, 0.9], position: [-0.475, -0.3, 0.15], albedo: 95}
  - {name: column_2, frame: base, shape: box, size: [0.04, 0.06, 0.9], position: [-0.475, 0.3, 0.15], albedo: 95}
  - {name: column_3, frame: base, shape: box, size: [0.04, 0.06, 0.9], position: [0.475, -0.3, 0.15], albedo: 95}
  - {name: column_4, frame: base, shape: box, size: [0.04, 0.06, 0.9], position: [0.475, 0.3, 0.15], albedo: 95}
  - {name: carriage_1, frame: rod_a, rod: 0, shape: box, size: [0.13, 0.08, 0.05], position: [-0.015, 0.0, 0.0], albedo: 160}
  - {name: carriage_2, frame: rod_a, rod: 2, shape: box, size: [0.13, 0.08, 0.05], position: [-0.015, 0.0, 0.0], albedo: 160}
  - {name: carriage_3, frame: rod_a, rod: 4, shape: box, size: [0.13, 0.08, 0.05], position: [0.095, 0.0, 0.0], albedo: 160}
  - {name: carriage_4, frame: rod_a, rod: 6, shape: box, size: [0.13, 0.08, 0.05], position: [0.095, 0.0, 0.0], albedo: 160}
  - {name: block_1, frame: rod_b, rod: 0, shape: box, size: [0.12, 0.04, 0.02], position: [0.04, 0.0, -0.02], albedo: 140}
  - {name: block_2, frame: rod_b, rod: 2, shape: box, size: [0.12, 0.04, 0.02], position: [0.04, 0.0, -0.02], albedo: 140}
  - {name: block_3, frame: rod_b, rod: 4, shape: box, size: [0.12, 0.04, 0.02], position: [0.04, 0.0, -0.02], albedo: 140}
  - {name: block_4, frame: rod_b, rod: 6, shape: box, size: [0.12, 0.04, 0.02], position: [0.04, 0.0, -0.02], albedo: 140}
  - {name: plate, frame: end_effector, shape: box, size: [0.2, 0.1, 0.015], position: [0.0, 0.0, -0.045], albedo: 110}
  - {name: mast, frame: end_effector, shape: cylinder, diameter: 0.025, length: 0.09, position: [0.0, 0.0, 0.045], albedo: 130}
