# %% [markdown]
# # Your own control law beside the built-in PID + H∞
#
# A control law is any object with `update(m)`: `m.t` [s] and, per joint, the reference `m.r`,
# the encoder angle `m.theta` [rad] and the sampled sensor torque `m.tau_s` [N m] (numpy
# arrays); it returns the commanded torque. `jtfsim.simulate(s, law=...)` runs it through the
# same actuator (lag, delay, torque limit) and the same run policy as the built-in law. Here: PD
# on the rotor angle with a gravity feed-forward at the reference, against the scenario's own
# PID + H∞ torque feedback. Run `python examples/05_custom_law.py [--quick] [--out DIR]`.

# %%
import math
import os
import sys
from pathlib import Path

import numpy as np

import jtfsim

OUT = sys.argv[sys.argv.index("--out") + 1] if "--out" in sys.argv else None  # --out DIR: save the figures there
QUICK = "--quick" in sys.argv or os.environ.get("JTFSIM_EXAMPLES_QUICK") == "1"


class PdGravity:
    """u = kp (r - theta) - kd omega_hat + m g r_c sin(r): PD plus the link's gravity at the reference."""

    def __init__(self, kp: float, kd: float, gravity_torque: float, dt: float):
        self.kp, self.kd, self.gravity_torque, self.dt = kp, kd, gravity_torque, dt
        self.reset()

    def reset(self) -> None:
        self.last_theta = None

    def update(self, m):
        theta = m.theta
        # backward-difference velocity from the encoder (zero on the first sample)
        omega = np.zeros_like(theta) if self.last_theta is None else (theta - self.last_theta) / self.dt
        self.last_theta = theta
        return self.kp * (m.r - theta) - self.kd * omega + self.gravity_torque * np.sin(m.r)


# %%
s = jtfsim.load_scenario("dynamic_load_0.7_hinf").with_values({"duration_s": 2.0 if QUICK else 6.0})
link = s.plant.link
law = PdGravity(kp=800.0, kd=25.0, gravity_torque=link.mass * 9.81 * link.radius, dt=s.control_period_s)

built_in = jtfsim.simulate(s)
mine = jtfsim.simulate(s, law=law)
for name, r in (("PID + H-inf (built in)", built_in), ("PD + gravity feed-forward", mine)):
    m = r.metrics
    print(f"{name:28s} {m.verdict:9s} RMS error {1e3 * m.rms_error_rad:7.3f} mrad, peak {1e3 * m.max_abs_error_rad:7.3f} mrad")

# %% [markdown]
# The user law has no linear realisation, so the linear side says so instead of analysing
# something else:

# %%
try:
    jtfsim.linearize(s, law=law)
except jtfsim.JtfsimError as err:
    print(f"linearize: {err}")
assert math.isfinite(mine.metrics.rms_error_rad)

# %% [markdown]
# A result draws itself: `plot()` returns a matplotlib Figure (tracking error, motor and sensor
# torques), which a notebook shows inline; `to_pandas()` is the time series with a time index.

# %%
fig = mine.plot()
if OUT:  # the figure as a file in DIR (made if missing)
    Path(OUT).mkdir(parents=True, exist_ok=True)
    fig.savefig(Path(OUT, "05_custom_law.png"), dpi=150)
    print(f"figure -> {Path(OUT, '05_custom_law.png')}")
