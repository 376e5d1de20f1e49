# Paper §5.2, Fig. 8: 7.2 kg link under gravity, sinusoidal reference, load inertia 1.9 kg m^2,
# torque feedback: none. Values not given here are the defaults (docs/model.md §2).
name: dynamic-load-1.9-none
duration_s: 6.0
seed: 7
plant:
  rotor: {inertia: 0.2, damping: 0.5}
  sensor: {stiffness: 2.0e5, damping: 8.0}
  link: {mass: 7.2, load_inertia: 1.9}
  gravity: true
actuator: {time_constant_s: 0.0015, delay_s: 0.0005, torque_limit: 150}
controller:
  rate_hz: 1000
  pid: {kp: 789.6, ki: 4961, kd: 25.13, derivative_filter_hz: 50}
  torque_feedback: none
# eased in over 1 s so an unstable mode grows from a small start and its rate can be measured
reference: {type: sine, amplitude: 0.3, frequency_hz: 0.5, fade_in_s: 1.0}
disturbance: {type: none}
# What this run must show (`jtfsim check`; docs/checking.md): stable, without torque feedback
expect:
  verdict: stable
  linear: stable
