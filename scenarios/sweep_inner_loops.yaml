# What the observer laws assume, mapped (docs/model.md §8): the disturbance observer (pid_dob)
# and the Kalman disturbance estimator (pid_kalman) with their nominal models' inertias
# mismatched by -50 % .. +50 % (controller.model_inertia_scale scales the DOB's J_n and the
# Kalman model's rotor and link inertias; both models ignore the actuator delay, as they always
# do), with and without torque-sensor noise, on the ramp-disturbance scenario. The table's
# rms_error_rad under the seeded noise torque is the attenuation; boundaries.json holds every
# load inertia where the loop changes stability, per law, mismatch and noise, bisected in
# simulation beside the linear prediction. The Kalman model's link is held at the dynamometer's
# 0.05 kg m^2 while the plant's varies, so the linear prediction and the bisection runs see the
# same filter. The DOB uses no torque sensor: its rows with and without noise must agree.
# Linear theory at these settings: DOB unstable above 0.66 / 0.79 / 0.93 kg m^2 at scale
# 0.5 / 1 / 1.5; Kalman above 0.048 / 1.20 / 2.59 kg m^2 (without noise).
# Run: jtfsim sweep scenarios/sweep_inner_loops.yaml --out runs/sweep_inner_loops
base: ramp_disturbance_none.yaml
set:
  duration_s: 6.0
  controller.kalman.load_inertia: 0.05
grid:
  controller.law: [pid_dob, pid_kalman]
  controller.model_inertia_scale: [0.5, 1.0, 1.5]
  controller.sensor_noise_rms: [0.0, 0.5]
  plant.link.load_inertia: [0.02, 0.04, 0.06, 0.1, 0.3, 0.6, 0.8, 1.0, 1.5, 2.0, 3.0, 4.0]
