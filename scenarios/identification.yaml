# Identification rehearsal (jtfsim identify): the documented multisine excitation on the
# reference of the position loop, no torque feedback, with the sensor noise and the encoder
# quantum a bench has. `jtfsim excitation --out signal.csv` writes the same reference as a
# file to run on hardware; log t, u, theta and tau_s at every control tick, then
# `jtfsim identify LOG --out DIR`. Values not given here are the defaults (docs/model.md §2).
name: identification
duration_s: 20.0
seed: 21
plant:
  rotor: {inertia: 0.2, damping: 0.5}
  sensor: {stiffness: 2.0e5, damping: 8.0}
  link: {mass: 7.2, load_inertia: 0.7}
  gravity: true
actuator: {time_constant_s: 0.0015, delay_s: 0.0005, torque_limit: 150}
controller:
  rate_hz: 1000
  pid: {kp: 789.6, ki: 4961, kd: 25.13, derivative_filter_hz: 50}
  torque_feedback: none
  sensor_noise_rms: 0.05        # N m
  encoder_resolution_rad: 6.0e-6  # about 20 bits per turn
# 1 mrad RMS over 1 s periods, lines 1 to 450 Hz (the excitation `jtfsim excitation` writes)
reference: {type: multisine, rms: 0.001, f_min_hz: 1.0, f_max_hz: 450.0, period_s: 1.0}
disturbance: {type: none}
