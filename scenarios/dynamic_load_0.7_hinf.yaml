# Paper §5.2, Fig. 8: 7.2 kg link under gravity, sinusoidal reference, load inertia 0.7 kg m^2,
# torque feedback: H-infinity load-decoupling design (§3, Theorem 1). Values not given here are the defaults (docs/model.md §2).
name: dynamic-load-0.7-hinf
duration_s: 6.0
seed: 7
plant:
  rotor: {inertia: 0.2, damping: 0.5}
  sensor: {stiffness: 2.0e5, damping: 8.0}
  link: {mass: 7.2, load_inertia: 0.7}
  gravity: true
actuator: {time_constant_s: 0.0015, delay_s: 0.0005, torque_limit: 150}
controller:
  rate_hz: 1000
  pid: {kp: 789.6, ki: 4961, kd: 25.13, derivative_filter_hz: 50}
  torque_feedback: {hinf: {w1: load}}   # Theorem 1: W1 = Lambda envelope over 0.7 and 1.9
# eased in over 1 s so an unstable mode grows from a small start and its rate can be measured
reference: {type: sine, amplitude: 0.3, frequency_hz: 0.5, fade_in_s: 1.0}
disturbance: {type: none}
# What this run must show (`jtfsim check`; docs/checking.md): stable (the paper, §5.2, Fig. 8);
# the RMS error within 10 % of the sampled linear loop's prediction for this reference, 3.478e-4 rad
# (the simulation agrees with it to 0.2 %)
expect:
  verdict: stable
  linear: stable
  rms_error_rad: {min: 3.12e-4, max: 3.83e-4}
