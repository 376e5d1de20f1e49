# The two-link direct-drive arm in a horizontal plane (jtfsim experiment arm2; docs/model.md §10):
# joint 1 (shoulder) holds at 0 while joint 2 (elbow) swings 0.3 rad at 1.5 Hz about 1.0 rad,
# carrying a 1 kg tip payload. The elbow's motion is a torque disturbance on joint 1 through
# the coupling inertia; each joint runs the testbed's PID and torque feedback (unity).
name: arm2-horizontal-unity
duration_s: 6.0
seed: 20
mechanism:  # the two-link arm: the default links of a chain (docs/model.md §10)
  type: chain
  plane: horizontal
  payload: {mass: 1.0, capacity: 2.0}
reference: {type: sine, amplitude: 0.0}  # joint 1, the shoulder
joints:
  - {}
  - {reference: {type: sine, amplitude: 0.3, frequency_hz: 1.5, offset: 1.0}}  # joint 2, the elbow
controller:
  torque_feedback: unity
