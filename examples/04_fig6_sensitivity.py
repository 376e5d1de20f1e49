# %% [markdown]
# # The paper's Fig. 6 from the API: disturbance sensitivity S_t estimated from logs
#
# The ramp experiment (§5.1) with a random torque disturbance on a light load, for no JTF,
# unity gain and the H∞ disturbance design; S_t = θ/τ_s estimated from each log (Welch, with
# coherence) against the exact sampled loop of `linearize`: the disturbance τ_ext drives both
# θ and τ_s, so S_t(z) = G_θ,τext(z) / G_τs,τext(z). (The continuous S_d χ of paper eq. 8
# leaves out the hold's half-period lag; see 02_design_inspect.py.)

# %%
import os
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import jtfsim

OUT = sys.argv[sys.argv.index("--out") + 1] if "--out" in sys.argv else None  # --out DIR: save the figures there
QUICK = "--quick" in sys.argv or os.environ.get("JTFSIM_EXAMPLES_QUICK") == "1"

names = ("none", "unity", "hinf")
scenarios = [
    jtfsim.load_scenario(f"ramp_disturbance_{name}", {"duration_s": 4.0 if QUICK else 20.0}) for name in names
]
runs = jtfsim.simulate_many(scenarios)

# %%
fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
level = {}
for name, s, run, colour in zip(names, scenarios, runs, ("C0", "C1", "C2"), strict=True):
    estimate = jtfsim.estimate_frequency_response(
        run["tau_s"], run["theta"] - run["reference"], s.controller.rate_hz
    )
    coherent = estimate.band(1.0, 100.0, coherence_min=0.9)
    f = estimate.frequency_hz
    ax.semilogx(
        f[coherent], estimate.magnitude_db[coherent], ".", ms=3, color=colour, label=f"{name}: estimated"
    )
    loop = jtfsim.linearize(s)[["theta", "tau_s"], "tau_ext"]
    g = loop(np.exp(2j * np.pi * f[coherent] * s.control_period_s))  # shape (2 outputs, 1 input, bins)
    model = g[0, 0] / g[1, 0]
    ax.semilogx(f[coherent], 20 * np.log10(np.abs(model)), "-", color=colour, lw=0.8, label=f"{name}: model")
    band = estimate.band(5.0, 30.0, coherence_min=0.9)
    level[name] = float(np.mean(estimate.magnitude_db[band]))
ax.set(xlabel="frequency [Hz]", ylabel="|S_t| [dB rad/(N m)]", title="Fig. 6: disturbance sensitivity")
ax.legend(fontsize="small", ncol=3)
for name in ("unity", "hinf"):
    print(f"{name}: {level['none'] - level[name]:.1f} dB below no JTF in 5-30 Hz")
if OUT:  # the figure as a file in DIR (made if missing), else on screen
    Path(OUT).mkdir(parents=True, exist_ok=True)
    fig.savefig(Path(OUT, "04_fig6_sensitivity.png"), dpi=150)
    print(f"figure -> {Path(OUT, '04_fig6_sensitivity.png')}")
else:
    plt.show()
