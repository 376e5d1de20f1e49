# The same controller at the lightest link (0.7 kg m^2).
name: light-link-hinf
duration_s: 3.0
plant:
  link: {mass: 7.2, load_inertia: 0.7}
controller:
  pid: {kp: 789.6, ki: 4961, kd: 25.13, derivative_filter_hz: 50}
  torque_feedback: {hinf: {w1: load, load_inertias: [0.7, 1.9]}}
reference: {type: sine, amplitude: 0.3, frequency_hz: 0.5, fade_in_s: 1.0}
expect:
  verdict: stable
  linear: stable
  rms_error_rad: {max: 1.0e-3}
