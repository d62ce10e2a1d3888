# One simulated calibration session of the 3-RPR, written as a dataset
# (docs/adding_a_mechanism.md, step 7):
#   pmcal simulate session.yaml -o session     then   pmcal observe session
# The scene is the package's built-in one (package/scene.yaml, installed with the plugin);
# the pose sets below make the configurations.
mechanism: rpr3
truth:    # the robot as built: the free parameters off their nominal values by 1 to 2.5 mm
  parameters: {a2_x: 0.4520, a3_x: -0.0015, a3_y: 0.5025, b2_y: 0.1288, b3_x: -0.1512,
               b3_y: 0.0010, l0_1: 0.3020, l0_2: 0.2985, l0_3: 0.3012}
# No base_rotation / base_translation sets (only the jacobian method reads them) and no
# locked sets (legs4 is the I4's); a short line along x_B for the straightness check.
pose_sets: {base_rotation: 0, base_translation: 0, identification: 15, validation: 6,
            line: 5, line_length: 0.15, locked: 0}
measurement: images
seed: 1
