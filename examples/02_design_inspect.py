# %% [markdown]
# # Design Q and inspect it with python-control
#
# `design_q` gives Q(s) and Q(z) as python-control transfer functions; `transfer_functions`
# gives the paper's χ = HQ − 1 and S_t = S_d χ; `pid_loop` and `linearize` are
# `control.StateSpace` objects with named signals, so `bode_plot`, `stability_margins` and
# `poles` work on them directly.

# %%
import sys
import warnings
from pathlib import Path

import control
import matplotlib.pyplot as plt
import numpy as np

import jtfsim

OUT = sys.argv[sys.argv.index("--out") + 1] if "--out" in sys.argv else None  # --out DIR: save the figures there
scenario = jtfsim.load_scenario("ramp_disturbance_hinf")
design = jtfsim.design_q(scenario)
print(design.q_continuous)
print(f"order {design.order}, gamma {design.gamma:.4g}, achieved norm {design.achieved_norm:.4g}")

# %% Bode magnitude and phase of chi and S_t for no JTF, unity and H-inf
f = np.geomspace(0.5, 400, 400)
w = 2 * np.pi * f
fig, (mag, phase) = plt.subplots(2, 1, sharex=True, figsize=(7, 5), layout="constrained")
for label, q in (("none", 0.0), ("unity", 1.0), ("H∞", design)):
    tf = jtfsim.transfer_functions(scenario, q)
    for name, g, style in (("χ", tf.chi, "--"), ("S_t", tf.S_t, "-")):
        response = g(1j * w)
        mag.semilogx(f, 20 * np.log10(np.abs(response)), style, label=f"{name}, {label}")
        phase.semilogx(f, np.degrees(np.unwrap(np.angle(response))), style)
mag.set(ylabel="magnitude [dB]")
mag.legend(fontsize="small", ncol=3)
phase.set(xlabel="frequency [Hz]", ylabel="phase [deg]")

# %% Margins of the PID loop and poles of the sampled closed loop
with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # python-control notes that it uses the frequency-response method
    gm, pm, _, _, wgc, _ = control.stability_margins(jtfsim.pid_loop(scenario))
print(
    f"PID loop: gain margin {20 * np.log10(gm):.1f} dB, phase margin {pm:.1f} deg at {wgc / 2 / np.pi:.1f} Hz"
)
for q, label in ((1.0, "unity"), (None, "H∞ (the scenario's own)")):
    for load in (0.7, 1.9):
        loop = jtfsim.linearize(scenario, q, load_inertia=load)
        top = max(abs(control.poles(loop)))
        print(f"{label:>24} at {load} kg m²: max |z| = {top:.5f} ({'stable' if top < 1 else 'unstable'})")
if OUT:  # the figure as a file in DIR (made if missing), else on screen
    Path(OUT).mkdir(parents=True, exist_ok=True)
    fig.savefig(Path(OUT, "02_design_inspect.png"), dpi=150)
    print(f"figure -> {Path(OUT, '02_design_inspect.png')}")
else:
    plt.show()
