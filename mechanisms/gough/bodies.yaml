# The Gough-Stewart platform's bodies, drawn by the realism presets (docs/rendering.md):
# the base and platform plates and a ball joint at each leg end. Sized from the nominal
# geometry (base anchors on a 0.5 m circle, platform anchors on 0.3 m, legs of radius
# 0.02). The plates lie under their joints, inside the anchor circles: the legs, which
# run outward and down from the platform, clear them.
bodies:
  - {name: base_plate, frame: base, shape: cylinder, diameter: 1.1, length: 0.03, position: [0.0, 0.0, -0.04], albedo: 90}
  - {name: platform_plate, frame: end_effector, shape: cylinder, diameter: 0.42, length: 0.015, position: [0.0, 0.0, -0.025], albedo: 150}
  - {name: ball_a1, frame: rod_a, rod: 0, shape: cylinder, diameter: 0.06, length: 0.05, albedo: 170}
  - {name: ball_a2, frame: rod_a, rod: 1, shape: cylinder, diameter: 0.06, length: 0.05, albedo: 170}
  - {name: ball_a3, frame: rod_a, rod: 2, shape: cylinder, diameter: 0.06, length: 0.05, albedo: 170}
  - {name: ball_a4, frame: rod_a, rod: 3, shape: cylinder, diameter: 0.06, length: 0.05, albedo: 170}
  - {name: ball_a5, frame: rod_a, rod: 4, shape: cylinder, diameter: 0.06, length: 0.05, albedo: 170}
  - {name: ball_a6, frame: rod_a, rod: 5, shape: cylinder, diameter: 0.06, length: 0.05, albedo: 170}
  - {name: ball_b1, frame: rod_b, rod: 0, shape: cylinder, diameter: 0.05, length: 0.04, albedo: 170}
  - {name: ball_b2, frame: rod_b, rod: 1, shape: cylinder, diameter: 0.05, length: 0.04, albedo: 170}
  - {name: ball_b3, frame: rod_b, rod: 2, shape: cylinder, diameter: 0.05, length: 0.04, albedo: 170}
  - {name: ball_b4, frame: rod_b, rod: 3, shape: cylinder, diameter: 0.05, length: 0.04, albedo: 170}
  - {name: ball_b5, frame: rod_b, rod: 4, shape: cylinder, diameter: 0.05, length: 0.04, albedo: 170}
  - {name: ball_b6, frame: rod_b, rod: 5, shape: cylinder, diameter: 0.05, length: 0.04, albedo: 170}
