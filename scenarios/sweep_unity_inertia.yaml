# Inertia sweep (docs/model.md §6): load inertia x torque-feedback type on the dynamic-load
# scenario. Linear theory (docs/model.md §3): unity gain loses stability near 1.04 kg m^2,
# no JTF near 3.9 kg m^2; the grid brackets both, and each transition is refined by
# bisection in simulation (boundaries.set, defaults in jtfsim/sweep/spec.py BISECTION_SET).
# Run: jtfsim sweep scenarios/sweep_unity_inertia.yaml --out runs/sweep_unity_inertia
base: dynamic_load_0.7_unity.yaml
grid:
  plant.link.load_inertia: [0.1, 0.3, 0.7, 1.0, 1.9, 3.0, 4.5]
  controller.torque_feedback: [none, unity]
