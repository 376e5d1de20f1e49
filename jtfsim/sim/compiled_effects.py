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
from jtfsim.plant.rotor_effects import FRICTION_KERNEL as FRICTION
from jtfsim.plant.rotor_effects import RIPPLE_KERNEL as RIPPLE
from jtfsim.plant.rotor_effects import CoggingEffect, FrictionEffect, RippleEffect

__all__ = ["FRICTION", "RIPPLE", "LanePeriods", "SerialPeriod", "enabled", "lane_kernel", "log_kernel", "tables"]
_ENV = "JTFSIM_PYTHON_EFFECTS"
# pow's exponent comes from the table at run time: a constant 2.0 would let LLVM turn pow into x * x
_SQUARE = 2.0


def tables(per_run: Sequence[Sequence]) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The kernel tables of several runs' (or joints') effect lists, or None if one cannot be compiled.

    Returns (spans, rows, params): spans[i] = (first row, rows) of list i; rows[r] = (kind,
    first parameter, parameters); params the parameters, flat.
    """
    spans, rows, params = [], [], [_SQUARE]
    for effects in per_run:
        spans.append((len(rows), len(effects)))
        for effect in effects:
            terms = getattr(effect, "kernel_terms", lambda: None)()
            if terms is None:
                return None
            kind, values = terms
            rows.append((kind, len(params), len(values)))
            params.extend(float(v) for v in values)
    as_rows = np.array(rows, dtype=np.int64).reshape(-1, 3)
    return np.array(spans, dtype=np.int64).reshape(-1, 2), as_rows, np.array(params, dtype=float)


def enabled() -> bool:
    """Whether the compiled path may be used: numba imports and the Python path is not forced."""
    return os.environ.get(_ENV, "") in ("", "0") and _kernels() is not None


@functools.cache
def _kernels():
    """The compiled functions (period, lane_torques), or None without numba."""
    try:
        import llvmlite.binding as llvm
        import mujoco
        from numba import njit, types
    except ImportError:
        return None
    library = [f for f in os.listdir(os.path.dirname(mujoco.__file__)) if f.startswith("libmujoco.so")]
    if not library:
        return None
    llvm.load_library_permanently(os.path.join(os.path.dirname(mujoco.__file__), sorted(library)[0]))
    c_sin = types.ExternalFunction("sin", types.float64(types.float64))
    c_exp = types.ExternalFunction("exp", types.float64(types.float64))
    c_pow = types.ExternalFunction("pow", types.float64(types.float64, types.float64))
    # mj_step(const mjModel*, mjData*): addresses as integers (the same registers on LP64)
    mj_step = types.ExternalFunction("mj_step", types.void(types.uint64, types.uint64))
    # mj_setState / mj_getState(m, d, state, sig): a simulation's state row in and out of its MjData
    mj_set_state = types.ExternalFunction("mj_setState", types.void(types.uint64, types.uint64, types.uint64, types.int32))
    mj_get_state = types.ExternalFunction("mj_getState", types.void(types.uint64, types.uint64, types.uint64, types.int32))

    @njit(nogil=True, cache=True)
    def term(rows, params, r, theta, omega, tau_a):
        # one effect's torque_at, operation for operation
        kind, at, n = rows[r, 0], rows[r, 1], rows[r, 2]
        if kind == 1:  # FrictionEffect.rotor_torque
            slide = omega / params[at + 3]
            slide = 1.0 if slide > 1.0 else (-1.0 if slide < -1.0 else slide)
            coulomb = params[at]
            level = coulomb + (params[at + 1] - coulomb) * c_exp(-c_pow(omega / params[at + 2], params[0]))
            return -level * slide
        # RippleEffect.torque_at: tau_a times the harmonic sum
        harmonic = 0.0
        for h in range(at, at + n, 3):
            harmonic += params[h + 1] * c_sin(params[h] * theta + params[h + 2])
        return tau_a * harmonic

    @njit(nogil=True, cache=True)
    def summed(rows, params, first, count, theta, omega, tau_a):
        # jtfsim.sim.effect_steps.summed_torque over each effect's torque_at
        total = 0.0
        for r in range(first, first + count):
            total += term(rows, params, r, theta, omega, tau_a)
        return total

    @njit(nogil=True, cache=True)
    def period(model, data, steps, qpos, qvel, act, qfrc, joints, spans, rows, params):
        # joints[j] = (rotor qpos, rotor dof, actuator state); spans[j] its effects' rows
        for _ in range(steps):
            for j in range(joints.shape[0]):
                dof = joints[j, 1]
                qfrc[dof] = summed(rows, params, spans[j, 0], spans[j, 1], qpos[joints[j, 0]], qvel[dof], act[joints[j, 2]])
            mj_step(model, data)

    @njit(nogil=True, cache=True)
    def lane_torques(angle, rate, actuator, force, spans, rows, params):
        for i in range(force.shape[0]):
            force[i] = summed(rows, params, spans[i, 0], spans[i, 1], angle[i], rate[i], actuator[i])

    @njit(nogil=True, cache=True)
    def lane_periods(models, datas, state, ids, steps, sig, joints, spans, rows, params, qpos, qvel, act, qfrc):
        # state[i]: lane i's integration-state row (mujoco.batch.Batch.state), loaded into its
        # MjData for the period and saved back after it (as a Batch call does); joints[j] =
        # (rotor qpos, rotor dof, actuator state) of joint j; qpos[i]... lane i's MjData fields;
        # spans lane-major (lane i, joint j at i * joints + j)
        n = joints.shape[0]
        width = state.shape[1] * 8  # bytes per row (float64)
        base = state.ctypes.data
        for at in range(ids.shape[0]):
            i = ids[at]
            address = np.uint64(base + i * width)
            mj_set_state(models[i], datas[i], address, sig)
            position, velocity, actuator, force = qpos[i], qvel[i], act[i], qfrc[i]
            for _ in range(steps):
                for j in range(n):
                    span = i * n + j
                    dof = joints[j, 1]
                    force[dof] = summed(
                        rows, params, spans[span, 0], spans[span, 1], position[joints[j, 0]], velocity[dof], actuator[joints[j, 2]]
                    )
                mj_step(models[i], datas[i])
            mj_get_state(models[i], datas[i], address, sig)

    @njit(nogil=True, cache=True)
    def lane_terms(angle, rate, actuator, out, spans, rows, params):
        # each lane's one effect's value, unsummed (a logged channel, as its log_at returns it)
        for i in range(out.shape[0]):
            out[i] = term(rows, params, spans[i, 0], angle[i], rate[i], actuator[i])

    return period, lane_torques, lane_periods, lane_terms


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
        self.kernel = _kernels()[2]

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
    kernel = _kernels()[3]
    ones = np.ones(len(logged))

    def record(angle, rate, tau_a, outputs) -> None:
        for (spans, rows, params), per_unit, out in zip(found, unit, outputs, strict=True):
            kernel(angle, rate, ones if per_unit else tau_a, out, spans, rows, params)

    return record
