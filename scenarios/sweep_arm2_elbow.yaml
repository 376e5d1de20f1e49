# Elbow-configuration sweep of the two-link arm (docs/model.md §10): unity torque
# feedback on both joints, the arm horizontal, 1.5 kg at the tip, the elbow held at q2 (the
# elbow reference's offset, amplitude 0) from stretched out (0) to folded (2 rad). Joint 1's
# load inertia M11(q2) falls as the elbow folds, so unity gain, unstable with the arm stretched
# out under this payload (sweep_arm2_payload.yaml), regains stability as the elbow folds; the
# configuration where it does, near q2 = 0.92 rad (measured in simulation 0.917 rad, the arm's
# linear model 0.923 rad), is bisected in simulation and set beside the arm's linear model
# (jtfsim/sweep/arm_linear.py). Joint 1's law is built for each case's
# own start configuration (`Scenario.joint` in jtfsim/scenario/schema.py).
# Run: jtfsim sweep scenarios/sweep_arm2_elbow.yaml --out runs/sweep_arm2_elbow
base: arm2_horizontal_unity.yaml
set:
  name: arm2-elbow-unity
  # joint 1 tracks the dynamic-load experiment's eased-in sine (a verdict the table can measure)
  reference: {type: sine, amplitude: 0.3, frequency_hz: 0.5, fade_in_s: 1.0}
  joints.1.reference: {type: sine, amplitude: 0.0, offset: 0.0}
  mechanism.payload: {mass: 1.5, capacity: 2.0}
grid:
  joints.1.reference.offset: [0.0, 0.4, 0.8, 1.2, 1.6, 2.0]
boundaries:
  axis: joints.1.reference.offset
  tolerance: 0.01
