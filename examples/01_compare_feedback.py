# %% [markdown]
# # No JTF, unity gain and H∞ at two loads
#
# A scenario built in code, varied with `with_values`, and run in lockstep with
# `simulate_many`: the paper's Fig. 8 in a few lines. Open as a notebook with jupytext, or run
# `python examples/01_compare_feedback.py [--quick] [--out DIR]`.

# %%
import os
import sys
from pathlib import Path

import matplotlib.pyplot as plt

import jtfsim

OUT = sys.argv[sys.argv.index("--out") + 1] if "--out" in sys.argv else None  # --out DIR: save the figures there
QUICK = "--quick" in sys.argv or os.environ.get("JTFSIM_EXAMPLES_QUICK") == "1"

base = jtfsim.load_scenario(
    {
        "name": "compare",
        "duration_s": 3.0 if QUICK else 6.0,
        "reference": {"type": "sine", "amplitude": 0.3, "frequency_hz": 0.5, "fade_in_s": 1.0},
    }
)
feedbacks = {
    "none": "none",
    "unity": "unity",
    # the load-decoupling design: W1 from the envelope of Lambda over both loads (Theorem 1)
    "hinf": {"hinf": {"w1": "load", "load_inertias": [0.7, 1.9]}},
}
cases = [
    (load, name, base.with_values({"plant.link.load_inertia": load, "controller.torque_feedback": fb}))
    for load in (0.7, 1.9)
    for name, fb in feedbacks.items()
]
runs = jtfsim.simulate_many([s for _, _, s in cases])

# %%
print(f"{'load':>6} {'Q':>6} {'verdict':>9} {'rms error [mrad]':>17} {'growth [1/s]':>13}")
for (load, name, _), run in zip(cases, runs, strict=True):
    m = run.metrics
    growth = "n/a" if m.growth_rate_per_s is None else f"{m.growth_rate_per_s:+.2f}"
    print(f"{load:6.1f} {name:>6} {m.verdict:>9} {1e3 * m.rms_error_rad:17.3f} {growth:>13}")

# %%
fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5), layout="constrained")
for (load, name, _), run in zip(cases, runs, strict=True):
    ax = axes[0 if load == 0.7 else 1]
    ax.plot(run["t"], 1e3 * (run["reference"] - run["theta"]), lw=0.8, label=name)
    ax.set(ylabel="error [mrad]", title=f"load {load} kg m²")
axes[0].legend()
axes[1].set_xlabel("time [s]")
if OUT:  # the figure as a file in DIR (made if missing), else on screen
    Path(OUT).mkdir(parents=True, exist_ok=True)
    fig.savefig(Path(OUT, "01_compare_feedback.png"), dpi=150)
    print(f"figure -> {Path(OUT, '01_compare_feedback.png')}")
else:
    plt.show()
