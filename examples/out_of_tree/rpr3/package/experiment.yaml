# The 3-RPR's default experiment (docs/adding_a_mechanism.md, step 9), shipped with the
# plugin in <prefix>/share/pmcal/mechanisms/rpr3/; scripts/check_walkthrough.sh runs it in CI:
#   pmcal experiment --mechanism rpr3 -o report
# Trial 0 renders the session below and measures it with the built-in board and legs
# observers; the Monte Carlo trials use direct observations with the noise those
# observers achieved. The scene is the package's scene.yaml, the session that of
# session.yaml.
mechanism: rpr3
truth:
  parameters: {a2_x: 0.4520, a3_x: -0.0015, a3_y: 0.5025, b2_y: 0.1288, b3_x: -0.1512,
               b3_y: 0.0010, l0_1: 0.3020, l0_2: 0.2985, l0_3: 0.3012}
pose_sets: {base_rotation: 0, base_translation: 0, identification: 15, validation: 6,
            line: 5, line_length: 0.15, locked: 0}
measurement: images
noise: matched
seed: 1
# ikm: board poses only; legs: leg lines only; joint: both; jacobian: J from the leg
# lines (each row of a 3-RPR's J is its leg's line, rpr3.cpp). A method that pmcal
# refuses for this mechanism is reported in results.json, the others still run.
methods: [ikm, legs, joint, jacobian]
proposed: legs
trials: 20
noise_scales: [1]
