# Our joint controller at the heaviest link it must carry (1.9 kg m^2): PID plus H-infinity
# torque feedback designed over our whole load range. CI fails if any of these stops holding.
name: heavy-link-hinf
duration_s: 3.0
plant:
  link: {mass: 7.2, load_inertia: 1.9}
controller:
  pid: {kp: 789.6, ki: 4961, kd: 25.13, derivative_filter_hz: 50}
  torque_feedback: {hinf: {w1: load, load_inertias: [0.7, 1.9]}}
reference: {type: sine, amplitude: 0.3, frequency_hz: 0.5, fade_in_s: 1.0}
expect:
  verdict: stable
  linear: stable
  rms_error_rad: {max: 1.0e-3}       # our tracking requirement: 1 mrad RMS
  gain_margin_db: {min: 6}           # the position loop's margins, a common design rule
  phase_margin_deg: {min: 30}
