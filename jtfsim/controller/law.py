"""The control-law seam: what a law gives the engines and the linear analysis, and user laws.

A built law (`pid_jtf`, or any registered in `jtfsim.setup.LAWS`) gives three things, each
defined once:

- ``kernel()``: a fresh per-tick object with ``update(r, theta, tau_s) -> u`` on plain
  floats of its joint (the single-run engine calls it once per tick) and ``preset(...)`` for
  a bumpless start;
- ``lanes(laws)`` (a classmethod): one vectorised object running many laws of its kind as
  array lanes, ``update(r, theta, tau_s) -> u`` on arrays and ``at_limit`` (the lockstep
  engine); each lane bit-identical to ``kernel()``;
- ``realisation()``: its linear discrete state-space form from the sampled measurements
  and the reference to the command (`Realisation`), or None for a law that has none.

A user's law is a plain Python object with ``update(m)``, where ``m`` is a `Measurement`
(``t``, and ``r``, ``theta``, ``tau_s`` as arrays with one entry per joint), returning the
commanded torque (a float or one entry per joint); ``reset()`` (optional) is called before
a run; ``realisation(dt)`` (optional) returns a `Realisation`. `UserLaw` adapts it. numpy only.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import Any

import numpy as np

from jtfsim.errors import JtfsimError

#: the law's inputs per joint, in this order: the reference and the two sampled measurements
LAW_INPUTS = ("r", "theta", "tau_s")


@dataclass(frozen=True)
class Measurement:
    """What a law sees at a tick: time [s], and per joint the reference and the sampled
    rotor angle [rad] and sensor torque [N m] (arrays of one entry per joint)."""

    t: float
    r: np.ndarray
    theta: np.ndarray
    tau_s: np.ndarray


@dataclass(frozen=True)
class Realisation:
    """x_{k+1} = a x_k + b v_k, u_k = c x_k + d v_k with v = (r, theta, tau_s) per joint.

    ``b`` and ``d`` have one column per input in `LAW_INPUTS` order (joint after joint),
    ``c`` and ``d`` one row per joint's command. ``dt`` is the control period [s].
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    dt: float
    states: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        n = self.a.shape[0]
        shapes = (self.a.shape, self.b.shape, self.c.shape, self.d.shape)
        joints = self.d.shape[0] if self.d.ndim == 2 else 0
        if (
            self.a.ndim != 2
            or self.a.shape != (n, n)
            or self.b.shape != (n, 3 * joints)
            or self.c.shape != (joints, n)
            or self.d.shape != (joints, 3 * joints)
            or joints < 1
        ):
            raise JtfsimError(
                f"law realisation: shapes a {shapes[0]}, b {shapes[1]}, c {shapes[2]}, d {shapes[3]} "
                "do not fit n states, 3 inputs (r, theta, tau_s) and 1 output per joint"
            )
        if not self.states:
            object.__setattr__(self, "states", tuple(f"law[{i}]" for i in range(n)))


def _clip(u: float, limit: float) -> float:
    return limit if u > limit else -limit if u < -limit else u


class _UserKernel:
    """One user-law instance on the engines' per-tick call: builds the `Measurement`, clips."""

    __slots__ = ("_law", "limits", "_dt", "_k")

    def __init__(self, law: Any, limits: tuple[float, ...], dt: float):
        self._law, self.limits, self._dt, self._k = law, limits, dt, 0
        reset = getattr(law, "reset", None)
        if reset is not None:
            reset()

    def preset(self, joint: int, *_: float) -> None:
        """A user law starts from its own reset(); the PID's bumpless preset does not apply."""

    def update(self, reference: list[float], theta: list[float], tau_s: list[float]) -> list[float]:
        m = Measurement(self._k * self._dt, np.array(reference), np.array(theta), np.array(tau_s))
        self._k += 1
        u = np.asarray(self._law.update(m), dtype=float).reshape(-1)
        joints = len(self.limits)
        if u.size != joints:
            raise JtfsimError(f"law.update returned {u.size} commands for {joints} joint{'s' * (joints > 1)}")
        return [_clip(x, limit) for x, limit in zip(u.tolist(), self.limits, strict=True)]


class _JointKernels:
    """The joints' own built-in laws side by side, one per-tick kernel each."""

    __slots__ = ("_kernels", "_one")

    def __init__(self, kernels: list):
        self._kernels = kernels
        self._one = kernels[0].update if len(kernels) == 1 else None  # the link's one joint: no loop

    def preset(self, joint: int, *state: float) -> None:
        self._kernels[joint].preset(*state)

    def update(self, reference: list[float], theta: list[float], tau_s: list[float]) -> list[float]:
        if self._one is not None:
            return [self._one(reference[0], theta[0], tau_s[0])]
        return [k.update(r, th, ts) for k, r, th, ts in zip(self._kernels, reference, theta, tau_s, strict=True)]


class LoopedLanes:
    """Lanes of per-tick kernels run one after the other: for laws without a vectorised form.

    Each kernel is one lane's law over every joint; inputs and outputs are one lane array per joint.
    """

    def __init__(self, kernels: list, limits: np.ndarray):
        self._kernels = kernels
        self._limits = limits  # (joints, lanes)
        self.at_limit = np.zeros(len(kernels), bool)

    def preset(self, lane: int, joint: int, *state: float) -> None:
        self._kernels[lane].preset(joint, *state)

    def update(self, reference: list, theta: list, tau_s: list) -> list[np.ndarray]:
        rows = [
            k.update(r, th, ts)
            for k, r, th, ts in zip(
                self._kernels,
                np.array(reference).T.tolist(),
                np.array(theta).T.tolist(),
                np.array(tau_s).T.tolist(),
                strict=True,
            )
        ]
        u = np.array(rows, dtype=float).reshape(len(self._kernels), -1).T
        self.at_limit = (np.abs(u) >= self._limits).any(axis=0)
        return list(u)


class _JointLanes:
    """Each joint's built-in laws over the lanes (its law class's ``lanes``), joint after joint."""

    def __init__(self, per_joint: list):
        self._per_joint = per_joint
        self.at_limit = np.zeros(0, bool)

    def preset(self, lane: int, joint: int, *state: float) -> None:
        self._per_joint[joint].preset(lane, *state)

    def update(self, reference: list, theta: list, tau_s: list) -> list[np.ndarray]:
        out, at_limit = [], None
        for laws, r, th, ts in zip(self._per_joint, reference, theta, tau_s, strict=True):
            out.append(laws.update(r, th, ts))
            at_limit = laws.at_limit if at_limit is None else at_limit | laws.at_limit
        self.at_limit = at_limit
        return out


class JointLaws:
    """The mechanism's law: each joint's built law, side by side (what a scenario's laws compile to)."""

    name = "per_joint"

    def __init__(self, laws: tuple):
        self.laws = laws

    @property
    def kinds(self) -> tuple:
        """What lanes of this law must share: each joint's law class."""
        return tuple(type(law) for law in self.laws)

    def kernel(self) -> _JointKernels:
        return _JointKernels([law.kernel() for law in self.laws])

    @classmethod
    def lanes(cls, laws: list[JointLaws]) -> _JointLanes:
        joints = range(len(laws[0].laws))
        return _JointLanes([type(laws[0].laws[j]).lanes([law.laws[j] for law in laws]) for j in joints])

    def realisation(self) -> Realisation | None:
        """The joints' realisations side by side (block diagonal; inputs joint after joint)."""
        parts = [law.realisation() for law in self.laws]
        if any(p is None for p in parts):
            return None
        return block_diagonal(parts)


def block_diagonal(parts: list[Realisation]) -> Realisation:
    """Independent realisations, one per joint, as one: states, inputs and outputs joint after joint."""
    if len(parts) == 1:
        return parts[0]
    n = [p.a.shape[0] for p in parts]
    total = sum(n)
    a, b = np.zeros((total, total)), np.zeros((total, 3 * len(parts)))
    c, d = np.zeros((len(parts), total)), np.zeros((len(parts), 3 * len(parts)))
    at = 0
    for j, p in enumerate(parts):
        block = slice(at, at + n[j])
        a[block, block], b[block, 3 * j : 3 * j + 3] = p.a, p.b
        c[j, block], d[j, 3 * j : 3 * j + 3] = p.c[0], p.d[0]
        at += n[j]
    states = tuple(f"joint{j + 1}.{s}" for j, p in enumerate(parts) for s in p.states)
    return Realisation(a, b, c, d, parts[0].dt, states)


class UserLaw:
    """A researcher's law object as a built law over every joint: a deep copy per run, each
    joint's torque limit applied.

    The commands go through the same actuators (lag, delay, torque limit) as the built-in
    laws'; they are clipped to +-limit here so the logs and the limit-cycle test see what the
    actuators receive.
    """

    name = "user"

    def __init__(self, law: Any, torque_limit: float | tuple[float, ...], dt: float):
        if not callable(getattr(law, "update", None)):
            raise JtfsimError(f"law: {type(law).__name__} has no update(m) method")
        limits = (torque_limit,) if isinstance(torque_limit, float | int) else tuple(torque_limit)
        self.law, self.limits, self.dt = law, tuple(float(x) for x in limits), dt

    @property
    def kinds(self) -> tuple:
        return (UserLaw, len(self.limits))

    def kernel(self) -> _UserKernel:
        return _UserKernel(copy.deepcopy(self.law), self.limits, self.dt)

    @classmethod
    def lanes(cls, laws: list[UserLaw]) -> LoopedLanes:
        return LoopedLanes([law.kernel() for law in laws], np.array([law.limits for law in laws]).T)

    def realisation(self) -> Realisation | None:
        make = getattr(self.law, "realisation", None)
        if make is None:
            return None
        found = make(self.dt)
        if not isinstance(found, Realisation):
            raise JtfsimError(f"law.realisation(dt) returned {type(found).__name__}, not a Realisation")
        if found.c.shape[0] != len(self.limits):
            raise JtfsimError(
                f"law.realisation(dt) has {found.c.shape[0]} command rows for {len(self.limits)} joints"
            )
        return found


def realisation_of(law: Any) -> Realisation:
    """The law's linear realisation, or a one-line JtfsimError if it has none."""
    found = law.realisation()
    if found is None:
        raise JtfsimError(
            f"control law {getattr(law, 'name', type(law).__name__)!r} has no linear realisation: "
            "give it realisation(dt) to analyse it"
        )
    return found
