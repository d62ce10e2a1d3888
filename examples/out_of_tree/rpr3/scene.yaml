# Three configurations of the 3-RPR in its built-in scene (docs/adding_a_mechanism.md,
# step 6): camera, board and render options come from the installed package's scene.yaml.
#   pmcal render scene.yaml -o render --overlay-truth
mechanism: rpr3
joints:                             # q1..q3 at (x, y, theta) = (0, 0, 0), (0.06, -0.04, 0.25), (-0.05, 0.08, -0.3)
  - [0.238540, 0.233877, 0.222015]
  - [0.323332, 0.197821, 0.283386]
  - [0.170548, 0.281977, 0.122486]
