# %% [markdown]
# # Sweep the load inertia from Python and plot the stability boundary
#
# Simulated growth rate of the tracking error against load inertia for no JTF and unity gain,
# beside the sampled linear loop's dominant pole and its stability boundary (`analyze`).

# %%
import os
import sys
from pathlib import Path

import control
import matplotlib.pyplot as plt
import numpy as np

import jtfsim

OUT = sys.argv[sys.argv.index("--out") + 1] if "--out" in sys.argv else None  # --out DIR: save the figures there
QUICK = "--quick" in sys.argv or os.environ.get("JTFSIM_EXAMPLES_QUICK") == "1"

base = jtfsim.load_scenario({"duration_s": 2.0 if QUICK else 6.0})
inertias = np.geomspace(0.3, 5.0, 4 if QUICK else 12)
fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
for feedback, colour in (("none", "C0"), ("unity", "C1")):
    s = base.with_values({"controller.torque_feedback": feedback})
    runs = jtfsim.simulate_many([s.with_values({"plant.link.load_inertia": float(j)}) for j in inertias])
    simulated = [np.nan if r.metrics.growth_rate_per_s is None else r.metrics.growth_rate_per_s for r in runs]
    fine = np.geomspace(inertias[0], inertias[-1], 30 if QUICK else 80)
    linear = [
        np.log(max(abs(control.poles(jtfsim.linearize(s, load_inertia=j))))) / s.control_period_s
        for j in fine
    ]
    ax.plot(inertias, simulated, "o", color=colour, label=f"{feedback}: simulated")
    ax.plot(fine, linear, "-", color=colour, lw=0.8, label=f"{feedback}: dominant pole (linear)")
    report = jtfsim.analyze(s, inertia_range=(inertias[0], inertias[-1]), grid_points=15 if QUICK else 40)
    for t in report["critical_load_inertia"]:
        ax.axvline(t["load_inertia"], color=colour, ls=":")
        print(f"{feedback}: becomes {t['becomes']} at {t['load_inertia']:.3f} kg m² (linear)")
ax.axhline(0.0, color="k", lw=0.5)
ax.set(xscale="log", xlabel="load inertia [kg m²]", ylabel="growth rate [1/s]")
ax.legend(fontsize="small")
if OUT:  # the figure as a file in DIR (made if missing), else on screen
    Path(OUT).mkdir(parents=True, exist_ok=True)
    fig.savefig(Path(OUT, "03_inertia_sweep.png"), dpi=150)
    print(f"figure -> {Path(OUT, '03_inertia_sweep.png')}")
else:
    plt.show()
