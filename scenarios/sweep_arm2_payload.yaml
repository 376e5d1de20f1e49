# Payload sweep of the two-link arm (issue 20, docs/model.md §10): unity torque feedback on both
# joints, the arm horizontal (no gravity torque), the elbow held at q2 = 0 (amplitude 0, offset
# 0: the arm stretched out, where joint 1 sees its largest load), the tip payload from 0 to 2 kg.
# Joint 1's load inertia rises with the payload (M11 = 1.04 + 0.42 m kg m^2 at q2 = 0), and
# unity gain loses stability as it does (the one-joint loop near 1.04 kg m^2, docs/model.md §3);
# the boundary in payload mass is bisected in simulation (boundaries.set, defaults in
# jtfsim/sweep/spec.py BISECTION_SET: a small step on joint 1, the elbow held) and set beside
# the arm's linear model where this build has it (jtfsim/sweep/arm_linear.py).
# The arm is the dynamic-load scenario's joint, twice (rotor, sensor, actuator, PID), with the
# arm section below; its plant.link is not used.
# Run: jtfsim sweep scenarios/sweep_arm2_payload.yaml --out runs/sweep_arm2_payload
#      (add --scheduler local for Dask)
base: dynamic_load_0.7_unity.yaml
set:
  name: arm2-payload-unity
  plant.gravity: false
  arm:
    plane: horizontal
    elbow_reference: {type: sine, amplitude: 0.0, offset: 0.0}
    payload: {mass: 0.0, capacity: 2.0}
grid:
  arm.payload.mass: [0.0, 0.5, 1.0, 1.5, 2.0]
boundaries:
  axis: arm.payload.mass
  tolerance: 0.01
