"""The per-step plant effects compiled with numba (optional): the same torques, bit for bit, without Python per physics step.

The reference is the pure-Python path (`jtfsim.sim.effect_steps`: each effect's
``torque_at`` from the state at every physics step). An effect that can be compiled says how
through ``kernel_terms()``: ``(kind, params)`` with `FRICTION` ``(F_c, F_s, v_s, omega_r)`` or
`RIPPLE` ``(n_1, f_1, phi_1, n_2, ...)``; this module evaluates them in the same float
operations in the same order, and calls the same C library's ``sin``, ``exp`` and ``pow`` that
Python's `math` and ``**`` call (by name, so LLVM neither folds ``pow(x, 2)`` into ``x * x``,
which differs from ``pow`` in the last bit for about one argument in a thousand, nor vectorises
them). The serial engine runs a whole control period in one compiled call, ``mj_step`` by
name from MuJoCo's own library on the run's own ``mjModel``/``mjData``; the lockstep engine
evaluates every lane's torque in one compiled call per physics step. Tests compare both with
the Python path (tests/test_compiled_effects.py).

Used only when numba imports (``pip install -e ".[fast]"`` in a checkout) and every per-step effect of the
run can be compiled; ``JTFSIM_PYTHON_EFFECTS=1`` forces the Python path. numba is imported and
the kernels compiled (cached on disk by numba) on the first run that needs them.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Sequence

import numpy as np

from jtfsim.plant import mjwarnings
from jtfsim.plant.rotor_effects import COGGING_KERNEL as COGGING
from jtfsim.plant.rotor_effects import FRICTION_KERNEL as FRICTION
from jtfsim.plant.rotor_effects import RIPPLE_KERNEL as RIPPLE
from jtfsim.plant.rotor_effects import CoggingEffect, FrictionEffect, RippleEffect

__all__ = [
    "COGGING", "FRICTION", "RIPPLE", "LanePeriods", "SerialPeriod", "channel_log", "enabled", "forced_python",
    "lane_kernel", "log_kernel", "tables", "torque_kernel",
]
_ENV = "JTFSIM_PYTHON_EFFECTS"
# pow's exponent comes from the table at run time: a constant 2.0 would let LLVM turn pow into x * x
_SQUARE = 2.0


def tables(per_run: Sequence[Sequence], terms: str = "kernel_terms") -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The kernel tables of several runs' (or joints') effect lists, or None if one cannot be compiled.

    Returns (spans, rows, params): spans[i] = (first row, rows) of list i; rows[r] = (kind,
    first parameter, parameters); params the parameters, flat. `terms`: the effects' method
    that says how (``kernel_terms``: their per-step torques; ``channel_terms``: their channels).
    """
    spans, rows, params = [], [], [_SQUARE]
    for effects in per_run:
        spans.append((len(rows), len(effects)))
        for effect in effects:
            found = getattr(effect, terms, lambda: None)()
            if found is None:
                return None
            kind, values = found
            rows.append((kind, len(params), len(values)))
            params.extend(float(v) for v in values)
    as_rows = np.array(rows, dtype=np.int64).reshape(-1, 3)
    return np.array(spans, dtype=np.int64).reshape(-1, 2), as_rows, np.array(params, dtype=float)


def enabled() -> bool:
    """Whether the compiled path may be used: numba imports and the Python path is not forced."""
    return not forced_python() and _kernels() is not None


def forced_python(switch: str = _ENV) -> bool:
    """Whether the environment variable `switch` forces the Python path (set, and not "0")."""
    return os.environ.get(switch, "") not in ("", "0")


def torque_kernel():
    """The compiled summed torque `summed(rows, params, first, count, theta, omega, tau_a)` over
    `tables`' rows, for other kernels to call (MuJoCo's library loaded), or None without numba."""
    kernels = _kernels()
    return None if kernels is None else kernels.summed


def channel_log(effects, theta: np.ndarray, omega: np.ndarray, tau_a: np.ndarray) -> np.ndarray | None:
    """One joint's effects' logged channels at every tick (ticks x channels), compiled from the
    logged rotor angle, rate and delivered torque; None if an effect's channels cannot be."""
    found = tables([effects], "channel_terms")
    if found is None or _kernels() is None:
        return None
    _, rows, params = found
    out = np.empty((theta.size, rows.shape[0]))
    _kernels().channels(rows, params, np.ascontiguousarray(theta), np.ascontiguousarray(omega), np.ascontiguousarray(tau_a), out)
    return out


@functools.cache
def _kernels():
    """The kernels module (jtfsim.sim.kernels), or None without numba."""
    try:
        from jtfsim.sim import kernels
    except ImportError:  # numba absent, or MuJoCo's library not found
        return None
    return kernels


class SerialPeriod:
    """A run's control period in one compiled call: each joint's effect torques, then mj_step, per physics step."""

    def __init__(self, model, data, stepped: list[tuple[int, int, int, list]]):
        found = tables([own for *_, own in stepped])
        if found is None:
            raise ValueError("an effect without kernel_terms")  # callers check `for_run` first
        self.spans, self.rows, self.params = found
        self.joints = np.array([(ri, dof, state) for ri, dof, state, _ in stepped], dtype=np.int64).reshape(-1, 3)
        self.model, self.data = model, data
        self.addresses = (np.uint64(model._address), np.uint64(data._address))
        self.views = (data.qpos, data.qvel, data.act, data.qfrc_applied)
        self.kernel = _kernels().period

    @classmethod
    def for_run(cls, model, data, stepped) -> SerialPeriod | None:
        """The compiled period of a run, or None (numba absent, forced off, or an effect that cannot be compiled)."""
        if not stepped or not enabled() or tables([own for *_, own in stepped]) is None:
            return None
        return cls(model, data, stepped)

    def __call__(self, steps: int) -> None:
        self.kernel(*self.addresses, steps, *self.views, self.joints, self.spans, self.rows, self.params)


def lane_kernel(stepped: list[list]):
    """A function writing every lane's summed torque from (angle, rate, force, actuator) views, or None."""
    if not enabled():
        return None
    found = tables(stepped)
    if found is None:
        return None
    spans, rows, params = found
    kernel = _kernels().lane_torques

    def torques(rotor) -> None:
        angle, rate, force, actuator = rotor
        kernel(angle, rate, actuator, force, spans, rows, params)

    return torques


class LanePeriods:
    """Every lane's control period in one compiled call: the lane's state row into its own MjData,
    per physics step each joint's effect torques from that state and mj_step, the row saved back.

    What `jtfsim.sim.effect_steps.lane_period` does with one `Batch.step(nstep=1)` call per
    physics step (a Batch call loads each simulation's row into an MjData, steps it and saves
    the row back), without a Python call or a Batch call per physics step; the lanes step on
    the model the serial engine steps (the setup's own). The Batch keeps the rows and the
    engine's views of them; MuJoCo's warnings are counted in each lane's MjData (`warnings`).
    A MuJoCo error inside a step is not caught (as in the serial engine's `SerialPeriod`).
    """

    def __init__(self, models: Sequence, state: np.ndarray, units: Sequence, per_lane: list[list[list]]):
        import mujoco

        found = tables([own for joints in per_lane for own in joints])
        if found is None:
            raise ValueError("an effect without kernel_terms")  # callers check `for_lanes` first
        self.spans, self.rows, self.params = found
        m = models[0]
        sig = int(mujoco.mjtState.mjSTATE_INTEGRATION)
        if state.shape[1] != mujoco.mj_stateSize(m, sig) or not state.flags.c_contiguous or state.dtype != np.float64:
            raise ValueError("the state rows are not the models' integration states")
        self.joints = np.array([(u.rotor_qpos, u.rotor_dof, u.motor_state) for u in units], dtype=np.int64).reshape(-1, 3)
        self.models = list(models)
        self.datas = [mujoco.MjData(model) for model in self.models]
        self.state, self.sig = state, sig
        # a lane's model is edited in place (a payload picked up): its address stays
        self.model_addresses = np.array([model._address for model in self.models], dtype=np.uint64)
        self.data_addresses = np.array([data._address for data in self.datas], dtype=np.uint64)
        from numba.typed import List

        # each lane's MjData fields the torques read and write, as the kernel's arrays
        self.fields = tuple(List([getattr(d, name) for d in self.datas]) for name in ("qpos", "qvel", "act", "qfrc_applied"))
        self.kernel = _kernels().lane_periods

    @classmethod
    def for_lanes(cls, models: Sequence, state: np.ndarray, units: Sequence, per_lane: list[list[list]]) -> LanePeriods | None:
        """The compiled periods of a batch's lanes (per_lane[i][j]: lane i's per-step effects on
        units[j]), or None (numba absent, forced off, or an effect that cannot be compiled)."""
        if not enabled() or tables([own for joints in per_lane for own in joints]) is None:
            return None
        return cls(models, state, units, per_lane)

    def __call__(self, ids: np.ndarray, steps: int) -> None:
        """One control period of the lanes `ids`."""
        self.kernel(
            self.model_addresses, self.data_addresses, self.state, ids, steps, self.sig,
            self.joints, self.spans, self.rows, self.params, *self.fields,
        )

    def warnings(self, lane: int) -> np.ndarray:
        """MuJoCo's warning counts of lane `lane` (the layout of `Batch.warning[i]`)."""
        return mjwarnings.counts(self.datas[lane])


class _Logged:
    """An effect whose one logged channel the kernel evaluates: friction and ripple log their own
    torque (`torque_at`), cogging its harmonic sum, which is the ripple term's with tau_a = 1
    (``1.0 * h`` is h, bit for bit)."""

    def __init__(self, effect):
        self.per_unit_torque = type(effect) is CoggingEffect
        self.terms = (RIPPLE, tuple(x for harmonic in effect.harmonics for x in harmonic)) if self.per_unit_torque else effect.kernel_terms()

    def kernel_terms(self):
        return self.terms


def log_kernel(logged: list[list]):
    """A function writing every lane's logged effect channels at a tick, or None.

    logged[i]: lane i's effects with channels (the lanes' channels alike). The function takes
    (angle, rate, tau_a, outputs): lane arrays, and one output row per channel, in channel order.
    """
    if not enabled() or not logged or not logged[0]:
        return None
    kinds = (FrictionEffect, RippleEffect, CoggingEffect)
    if any(type(e) not in kinds or len(e.channels) != 1 for effects in logged for e in effects):
        return None
    per_channel = list(zip(*[[_Logged(e) for e in effects] for effects in logged], strict=True))
    found = [tables([[e] for e in lanes]) for lanes in per_channel]
    if any(f is None for f in found):
        return None
    unit = [lanes[0].per_unit_torque for lanes in per_channel]  # a channel's kind is the same on every lane
    kernel = _kernels().lane_terms
    ones = np.ones(len(logged))

    def record(angle, rate, tau_a, outputs) -> None:
        for (spans, rows, params), per_unit, out in zip(found, unit, outputs, strict=True):
            kernel(angle, rate, ones if per_unit else tau_a, out, spans, rows, params)

    return record
