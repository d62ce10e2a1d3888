# One simulated Gough-Stewart session written as a dataset, on the built-in gough scene:
#   pmcal simulate examples/gough/session.yaml -o session
#   pmcal observe session && pmcal calibrate session --method jacobian -o session/result.yaml
mechanism: gough
truth:
  tolerances: {free: 0.002}   # each of the 30 free parameters 2 mm (sd) off its nominal
pose_sets: {base_rotation: 0, base_translation: 0, identification: 20, validation: 8,
            line: 5, line_length: 0.15, locked: 0}
measurement: images
seed: 2
