# The two-link direct-drive arm in a vertical plane (jtfsim experiment arm2; docs/model.md §10):
# link 1 horizontal, the elbow at 0.5 rad, a 1 kg tip payload; the arm starts at rest with the
# integrators empty and no gravity model anywhere, so gravity (33 N m on joint 1) is a load
# torque each joint must reject (unity torque feedback).
name: arm2-vertical-unity
duration_s: 3.0
seed: 20
mechanism:  # the two-link arm: the default links of a chain (docs/model.md §10)
  type: chain
  plane: vertical
  payload: {mass: 1.0, capacity: 2.0}
reference: {type: sine, amplitude: 0.0}  # joint 1, the shoulder
joints:
  - {}
  - {reference: {type: sine, amplitude: 0.0, offset: 0.5}}  # joint 2, the elbow
controller:
  torque_feedback: unity
# What this run must show (`jtfsim check`; docs/checking.md): both joints stable, in the run
# and in the coupled linear loop
expect:
  linear: stable
  joint_1: {verdict: stable}
  joint_2: {verdict: stable}
