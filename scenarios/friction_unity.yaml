# Bearing friction through velocity reversals (jtfsim experiment friction; docs/model.md §9).
# The paper's rotor and sensor with the 0.7 kg m^2 link on a vertical axis (no gravity
# torque); the rotor tracks a slow 0.05 rad, 0.5 Hz sine (peak speed 0.16 rad/s), reversing
# twice a second. Friction on the rotor: Coulomb 1.0 N m rising to 1.5 N m breakaway below
# the Stribeck velocity 0.05 rad/s (viscous friction stays plant.rotor.damping), about 1 % of
# the 150 N m motor's peak torque: the order of the bearing and seal friction of a direct-drive
# joint of this size. Torque feedback: unity.
name: friction-unity
duration_s: 6.0
seed: 5
plant:
  link: {mass: 7.2, load_inertia: 0.7}
  gravity: false
  effects:
    - {type: friction, coulomb: 1.0, static: 1.5, stribeck_velocity: 0.05, regularisation_velocity: 0.001}
controller:
  torque_feedback: unity
reference: {type: sine, amplitude: 0.05, frequency_hz: 0.5}
