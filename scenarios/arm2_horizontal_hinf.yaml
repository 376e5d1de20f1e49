# The two-link direct-drive arm in a horizontal plane (jtfsim experiment arm2; docs/model.md §10):
# joint 1 (shoulder) holds at 0 while joint 2 (elbow) swings 0.3 rad at 1.5 Hz about 1.0 rad,
# carrying a 1 kg tip payload. The elbow's motion is a torque disturbance on joint 1 through
# the coupling inertia; each joint runs the testbed's PID and torque feedback (hinf).
name: arm2-horizontal-hinf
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
  torque_feedback: {hinf: {w1: load}}   # load-decoupling design over each joint's resolved range
# What this run must show (`jtfsim check`; docs/checking.md): the coupled linear loop stable;
# joint 1's RMS error (the elbow's swing coupled into it) within 10 % of the linear loop's
# prediction at the swing's centre, 1.912e-3 rad (the simulation agrees with it to 1.1 %); joint 2
# stable. Joint 1's verdict is not stated: its log, a forced response, does not settle it.
expect:
  linear: stable
  joint_1: {rms_error_rad: {min: 1.72e-3, max: 2.11e-3}}
  joint_2: {verdict: stable}
