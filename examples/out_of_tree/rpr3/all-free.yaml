# The nominal geometry with every parameter free but the rod radius (formats.md:
# `fixed` lists exactly the fixed ones): `pmcal identifiability` then shows the six
# directions that no measurement sees (docs/adding_a_mechanism.md, step 5).
mechanism: rpr3
fixed: [rod_radius]
