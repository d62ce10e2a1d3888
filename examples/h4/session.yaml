# One simulated H4 session written as a dataset, on the built-in h4 scene:
#   pmcal simulate examples/h4/session.yaml -o session
#   pmcal observe session && pmcal calibrate session --method joint -o session/result.yaml
mechanism: h4
truth:
  tolerances: {free: 0.002}   # each of the 14 free parameters 2 mm (sd) off its nominal
# base_rotation gives the Jacobian method z_B; no locked sets (legs4 is the I4's).
pose_sets: {base_rotation: 10, base_translation: 10, identification: 20, validation: 8,
            line: 5, line_length: 0.2, locked: 0}
measurement: images
seed: 2
