# Paper §5.1, Figs. 3, 5, 6: the sensor coupled to a light dynamometer load (no gravity
# torque); the rotor follows a 1 rad/s ramp while seeded band-limited random torque acts
# on the load. Torque feedback: H-infinity disturbance design (§2.3, §4).
name: ramp-disturbance-hinf
duration_s: 20.0
seed: 11
plant:
  link: {mass: 1.0, payload_inertia: 0.01, load_inertia: 0.05}
  gravity: false
controller:
  torque_feedback: {hinf: {w1: disturbance}}   # §2.3: W1 = S_d / ||S_d||, two-block roll-off
reference: {type: ramp, rate: 1.0}
disturbance: {type: noise, rms: 5.0, bandwidth_hz: 100}
