# Payload sweep of the two-link arm (docs/model.md §10): unity torque feedback on both
# joints, the arm horizontal (no gravity torque), the elbow held at q2 = 0 (amplitude 0, offset
# 0: the arm stretched out, where joint 1 sees its largest load), the tip payload from 0 to 2 kg.
# Joint 1's load inertia rises with the payload (M11 = 1.04 + 0.42 m kg m^2 at q2 = 0) and unity
# gain loses stability as it does: near 1.05 kg (measured in simulation 1.055 kg, the arm's linear
# model 1.052 kg). The boundary in payload mass is bisected in simulation (boundaries.set,
# defaults in jtfsim/sweep/spec.py BISECTION_SET: a small step on joint 1, the elbow held) and set
# beside the arm's linear model (jtfsim/sweep/arm_linear.py). sweep.csv has each joint's verdict
# and errors (columns _1, _2) beside the arm's, the worse joint's.
# Run: jtfsim sweep scenarios/sweep_arm2_payload.yaml --out runs/sweep_arm2_payload
#      (add --scheduler local for Dask)
base: arm2_horizontal_unity.yaml
set:
  name: arm2-payload-unity
  # joint 1 tracks the dynamic-load experiment's eased-in sine (a verdict the table can measure)
  reference: {type: sine, amplitude: 0.3, frequency_hz: 0.5, fade_in_s: 1.0}
  joints.1.reference: {type: sine, amplitude: 0.0, offset: 0.0}
  mechanism.payload: {mass: 0.0, capacity: 2.0}
grid:
  mechanism.payload.mass: [0.0, 0.5, 1.0, 1.5, 2.0]
boundaries:
  axis: mechanism.payload.mass
  tolerance: 0.01
