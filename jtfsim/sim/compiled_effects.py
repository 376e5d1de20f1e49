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

from jtfsim.plant.rotor_effects import COGGING_KERNEL as COGGING
from jtfsim.plant.rotor_effects import FRICTION_KERNEL as FRICTION
from jtfsim.plant.rotor_effects import RIPPLE_KERNEL as RIPPLE

__all__ = ["COGGING", "FRICTION", "RIPPLE", "channel_log", "SerialPeriod", "enabled", "forced_python", "lane_kernel", "tables", "torque_kernel"]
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
    return None if kernels is None else kernels[2]


def channel_log(effects, theta: np.ndarray, omega: np.ndarray, tau_a: np.ndarray) -> np.ndarray | None:
    """One joint's effects' logged channels at every tick (ticks x channels), compiled from the
    logged rotor angle, rate and delivered torque; None if an effect's channels cannot be."""
    found = tables([effects], "channel_terms")
    if found is None or _kernels() is None:
        return None
    _, rows, params = found
    out = np.empty((theta.size, rows.shape[0]))
    _kernels()[3](rows, params, np.ascontiguousarray(theta), np.ascontiguousarray(omega), np.ascontiguousarray(tau_a), out)
    return out


@functools.cache
def _kernels():
    """The compiled functions (period, lane_torques, summed, channels), or None without numba."""
    try:
        from jtfsim.sim import kernels
    except ImportError:  # numba absent, or MuJoCo's library not found
        return None
    return kernels.period, kernels.lane_torques, kernels.summed, kernels.channels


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
        self.kernel = _kernels()[0]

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
    kernel = _kernels()[1]

    def torques(rotor) -> None:
        angle, rate, force, actuator = rotor
        kernel(angle, rate, actuator, force, spans, rows, params)

    return torques
