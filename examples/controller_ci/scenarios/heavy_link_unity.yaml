# Why we do not ship unity-gain torque feedback: at the heavy link it goes unstable. If a
# change to the plant model made it stable, our reasons would need looking at again.
name: heavy-link-unity
duration_s: 3.0
plant:
  link: {mass: 7.2, load_inertia: 1.9}
controller:
  pid: {kp: 789.6, ki: 4961, kd: 25.13, derivative_filter_hz: 50}
  torque_feedback: unity
reference: {type: sine, amplitude: 0.3, frequency_hz: 0.5, fade_in_s: 1.0}
expect:
  verdict: unstable
  linear: unstable
