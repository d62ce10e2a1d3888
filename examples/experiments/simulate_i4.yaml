# `pmcal simulate simulate_i4.yaml -o session/` writes a simulated I4 session as a
# dataset: images/ and camera.yaml (run `pmcal observe session/` next), and truth/.
# With `measurement: direct`, the observations are written directly, with `noise`.
mechanism: i4
truth:
  parameters: {L: 0.9949, D: 0.0703, q02: 1.3886, q04: 1.3890}
  # tolerances: {H: 0.002, S: 0.002}   # or draw the truth around these values (sd, m)
pose_sets: {base_rotation: 20, base_translation: 20, identification: 20, validation: 10,
            line: 11, locked: 3}
measurement: images
seed: 1
