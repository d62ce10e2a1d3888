# The Gough-Stewart platform through every method (docs/experiments.md, "Other mechanisms"):
# the built-in gough scene, a truth 2 mm (sd) from the nominal on each of the 30 free
# parameters, images through the observers in trial 0, then matched-noise Monte Carlo.
#   pmcal experiment examples/experiments/gough.yaml -o gough-report
mechanism: gough
truth:
  tolerances: {free: 0.002}
# The Jacobian method reads leg lines only, so no base-axes sets; a 150 mm line along x_B.
pose_sets: {base_rotation: 0, base_translation: 0, identification: 30, validation: 10, line: 6, line_length: 0.15}
measurement: images
noise: matched
seed: 3
methods: [ikm, legs, jacobian, joint]
proposed: jacobian
trials: 100
