# The I4's bodies, drawn by the realism presets (docs/rendering.md): two actuator rails
# along x_B, four carriages, the two platform parts, the central plate and the board's
# mast. Positions from the nominal geometry (H = 0.4, S = 0.08, rod spacing 0.1). Kept
# out of the rods' way as on the robot: the rails run under the carriages and outboard of
# the joints A_i (the rods leave A_i inward and down), the platform parts and the plate
# lie under the joints B_i, the mast rises from E between the two parts to the board.
bodies:
  # Rails: y = -+(H + 0.045), under the carriages (z < 0), across the workspace in x.
  - {name: rail_1, frame: base, shape: box, size: [3.0, 0.05, 0.05], position: [0.75, -0.445, -0.045], albedo: 95}
  - {name: rail_2, frame: base, shape: box, size: [3.0, 0.05, 0.05], position: [0.75, 0.445, -0.045], albedo: 95}
  # Carriages: centred between a leg's two rods (rod 2i is at -0.05 along x_B), mostly
  # outboard of A_i, over the rail.
  - {name: carriage_1, frame: rod_a, rod: 0, shape: box, size: [0.18, 0.07, 0.035], position: [0.05, -0.03, 0.0], albedo: 160}
  - {name: carriage_2, frame: rod_a, rod: 2, shape: box, size: [0.18, 0.07, 0.035], position: [0.05, -0.03, 0.0], albedo: 160}
  - {name: carriage_3, frame: rod_a, rod: 4, shape: box, size: [0.18, 0.07, 0.035], position: [0.05, 0.03, 0.0], albedo: 160}
  - {name: carriage_4, frame: rod_a, rod: 6, shape: box, size: [0.18, 0.07, 0.035], position: [0.05, 0.03, 0.0], albedo: 160}
  # Platform parts: a bar under the joints B of legs 1, 2 (part 0) and 3, 4 (part 1);
  # rod 0 (leg 1) and rod 4 (leg 3) are at x = centre - S - 0.05.
  - {name: part_0, frame: rod_b, rod: 0, shape: box, size: [0.32, 0.04, 0.02], position: [0.13, 0.0, -0.02], albedo: 140}
  - {name: part_1, frame: rod_b, rod: 4, shape: box, size: [0.32, 0.04, 0.02], position: [0.13, 0.0, -0.02], albedo: 140}
  # The central plate under both parts, and the mast from E up to the board (0.3 m).
  - {name: plate, frame: end_effector, shape: box, size: [0.14, 0.18, 0.015], position: [0.0, 0.0, -0.04], albedo: 110}
  - {name: mast, frame: end_effector, shape: cylinder, diameter: 0.03, length: 0.29, position: [0.0, 0.0, 0.145], albedo: 130}
