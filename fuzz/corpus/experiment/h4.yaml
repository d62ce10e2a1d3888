# The H4 through every method (docs/experiments.md, "Other mechanisms"): the built-in h4
# scene, a truth 2 mm (sd) from the nominal on each of the 14 free parameters, images
# through the observers in trial 0, then matched-noise Monte Carlo.
#   pmcal experiment examples/experiments/h4.yaml -o h4-report
mechanism: h4
truth:
  tolerances: {free: 0.002}
# base_rotation gives z_B to the Jacobian method (docs/identification.md); the equal
# displacements of an H4 run along z_B too, so x_B is refined with the geometry.
pose_sets: {base_rotation: 10, base_translation: 10, identification: 30, validation: 10, line: 6, line_length: 0.2}
measurement: images
noise: matched
seed: 3
methods: [ikm, legs, jacobian, joint]
proposed: jacobian
trials: 100
