"""The joint against an environment for the API: the link's driving-point impedance, passivity, the Z-width."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from jtfsim.api.chains import built_law
from jtfsim.api.designs import torque_filter_of
from jtfsim.api.scenarios import ScenarioLike, load_scenario, one_joint
from jtfsim.errors import JtfsimError
from jtfsim.linear import continuous_port, link_port, sampled
from jtfsim.plant.parameters import joint_parameters


@dataclass(frozen=True)
class InteractionModels:
    """The link's port as discrete python-control objects (``dt`` the control period).

    Attributes
    ----------
    Z : control.StateSpace
        The driving-point impedance: input ``v_link``, the link's mean velocity over the tick
        [rad/s]; output ``tau_link``, the torque the environment holds on the link over it [N m].
    Y : control.StateSpace
        Its inverse, the admittance: input ``tau_link``, output ``v_link``.
    """

    Z: Any
    Y: Any


def _port(scenario: ScenarioLike, q: Any, joint: int | None, law: Any, what: str):
    s = one_joint(load_scenario(scenario), joint, what)
    built = built_law(s, law)
    realisation = sampled.law_realisation(s, None if built else torque_filter_of(s, q), built)
    return s, joint_parameters(s), realisation


def driving_point_impedance(scenario: ScenarioLike, q: Any = None, *, joint: int | None = None, law: Any = None):
    """The link's driving-point impedance Z(z) and admittance Y(z) of the sampled loop.

    The environment holds a torque on the link over each tick (as the engines apply one) and
    the link's velocity paired with it is its mean over the tick, (theta_l,k+1 - theta_l,k)/dt,
    so that sum tau v dt is exactly the work done on the joint: Re Z(e^{j w dt}) >= 0 up to
    Nyquist, with a stable loop, is passivity against every held torque (docs/interaction.md).
    The hold, the exact delay and the law's realisation are in the loop; the link's own inertia
    is part of Z (lossless: it adds nothing to Re Z).

    Parameters
    ----------
    scenario : Scenario, str, pathlib.Path or dict
        Any one-joint scenario and law (anything `load_scenario` accepts).
    q : optional
        The torque filter, as in `linearize` (None: the scenario's own).
    joint : int, optional
        On a chain, the joint (1, 2, ...) whose one-joint scenario to analyse.
    law : object, optional
        A user's law with a ``realisation(dt)`` instead of the scenario's.

    Returns
    -------
    InteractionModels
        ``Z`` (input ``v_link`` [rad/s], output ``tau_link`` [N m]) and ``Y``, both discrete
        ``control.StateSpace`` at the control period.

    Raises
    ------
    JtfsimError
        A scenario that cannot be built, a law without a realisation, a bad `joint`.

    Examples
    --------
    >>> m = driving_point_impedance({"controller": {"law": "impedance", "impedance": {"stiffness": 500.0}}})
    >>> m.Z.input_labels, m.Z.output_labels, m.Z.dt
    (['v_link'], ['tau_link'], 0.001)
    """
    import control

    s, p, realisation = _port(scenario, q, joint, law, "driving_point_impedance")
    a, b, c, d, states = link_port.admittance_matrices(p, realisation)
    inverse = 1.0 / d[0, 0]
    name = s.name.replace(".", "_")  # python-control reserves '.' in system names
    y = control.ss(a, b, c, d, p.dt, inputs=["tau_link"], outputs=["v_link"], states=list(states), name=f"{name}_Y")
    z = control.ss(
        a - b @ c * inverse, b * inverse, -c * inverse, np.array([[inverse]]), p.dt,
        inputs=["v_link"], outputs=["tau_link"], states=list(states), name=f"{name}_Z",
    )
    return InteractionModels(z, y)


def passivity(
    scenario: ScenarioLike, q: Any = None, *, joint: int | None = None, law: Any = None, frequency_hz: Any = None
) -> link_port.Passivity:
    """Is the joint passive at its link? The passivity test and index of Z(e^{j w dt}).

    Passive when the free joint's loop is stable and Re Z >= 0 at every frequency of the grid
    (no tolerance); the index is the least Re Z and where it is.

    Parameters
    ----------
    scenario : Scenario, str, pathlib.Path or dict
        Any one-joint scenario and law.
    q : optional
        The torque filter, as in `linearize`.
    joint : int, optional
        On a chain, the joint whose scenario to analyse.
    law : object, optional
        A user's law with a ``realisation(dt)``.
    frequency_hz : array_like, optional
        The grid [Hz]; default 400 log-spaced points from 1e-5 of Nyquist to Nyquist.

    Returns
    -------
    jtfsim.linear.link_port.Passivity
        ``passive``, ``stable`` (the free loop), ``min_real`` [N m s/rad] at ``at_hz``,
        ``frequency_hz`` and ``impedance`` (Z on the grid), ``loop`` (the free loop's poles).

    Examples
    --------
    >>> wall = {"controller": {"law": "impedance", "impedance": {"stiffness": 200.0, "damping": 2.0}}}
    >>> passivity(wall).passive
    True
    """
    _, p, realisation = _port(scenario, q, joint, law, "passivity")
    grid = None if frequency_hz is None else _grid(frequency_hz, p.dt)
    return link_port.passivity(p, realisation, grid)


def continuous_passivity(
    scenario: ScenarioLike,
    q: Any = None,
    *,
    joint: int | None = None,
    law: Any = None,
    frequency_hz: Any = None,
    aliases: int = continuous_port.ALIASES,
) -> continuous_port.ContinuousPassivity:
    """Is the joint passive against every continuous velocity on its link? Colgate & Brown's port.

    `passivity` answers for torques held over each tick (the engines' external torque); this
    answers for an environment that imposes any continuous velocity, its content below
    ``aliases + 1/2`` sampling frequencies, through the hold and the sampler (the lifted
    frequency response, docs/interaction.md). On a rigid device with a sampled wall it is
    Colgate & Brown's b > K dt/2 + |B|.

    Parameters
    ----------
    scenario, q, joint, law : optional
        As in `passivity`.
    frequency_hz : array_like, optional
        The grid [Hz]; default 200 log-spaced points from 1e-4 of Nyquist to Nyquist.
    aliases : int
        The aliases |m| <= aliases of each frequency that the environment's velocity may hold.

    Returns
    -------
    jtfsim.linear.continuous_port.ContinuousPassivity
        ``passive``, ``stable`` (the loop with the link clamped), ``min_margin`` (the least
        fraction of the joint's own dissipation left, >= 0 passive) at ``at_hz``, ``margin``
        and ``fundamental`` (the describing impedance) on ``frequency_hz``, and
        ``static_stiffness`` [N m/rad] at DC (negative: not passive, whatever the margin).

    Examples
    --------
    >>> wall = {"controller": {"law": "impedance", "impedance": {"stiffness": 200.0, "damping": 2.0}}}
    >>> continuous_passivity(wall).passive
    True
    """
    _, p, realisation = _port(scenario, q, joint, law, "continuous_passivity")
    grid = None if frequency_hz is None else _grid(frequency_hz, p.dt)
    if isinstance(aliases, bool) or not isinstance(aliases, int) or aliases < 0:
        raise JtfsimError(f"aliases: expected a whole number >= 0, found {aliases!r}")
    return continuous_port.continuous_passivity(p, realisation, grid, aliases)


def _grid(frequency_hz: Any, dt: float) -> np.ndarray:
    try:
        f = np.atleast_1d(np.asarray(frequency_hz, float))
    except (TypeError, ValueError):
        raise JtfsimError(f"frequency_hz: expected numbers, found {type(frequency_hz).__name__}") from None
    if f.size == 0 or not np.all(np.isfinite(f)) or f.min() <= 0 or f.max() > 0.5 / dt:
        raise JtfsimError(f"frequency_hz: expected finite frequencies in (0, {0.5 / dt:g}] Hz (Nyquist)")
    return f


def coupled_stability(
    scenario: ScenarioLike,
    environment_stiffness: float,
    environment_damping: float = 0.0,
    *,
    q: Any = None,
    joint: int | None = None,
    law: Any = None,
) -> sampled.ClosedLoop:
    """The joint coupled to an environment on its link, a spring k_e and a damper b_e to ground.

    The environment is part of the continuous plant, so the coupled loop is sampled exactly
    (hold, delay); its poles decide stability.

    Parameters
    ----------
    scenario : Scenario, str, pathlib.Path or dict
        Any one-joint scenario and law.
    environment_stiffness : float
        k_e [N m/rad], >= 0.
    environment_damping : float
        b_e [N m s/rad], >= 0.
    q, joint, law : optional
        As in `passivity`.

    Returns
    -------
    jtfsim.linear.sampled.ClosedLoop
        ``stable``, ``poles``, ``dominant_frequency_hz``, ``growth_rate_per_s``.

    Examples
    --------
    >>> coupled_stability({"controller": {"torque_feedback": "unity"}}, 1e4).stable
    True
    """
    _, p, realisation = _port(scenario, q, joint, law, "coupled_stability")
    return link_port.coupled_loop(p, realisation, float(environment_stiffness), float(environment_damping))


def z_width(
    scenario: ScenarioLike,
    stiffness: Any,
    damping: Any,
    *,
    environment_stiffness: float = 0.0,
    environment_damping: float = 0.0,
    q: Any = None,
    joint: int | None = None,
) -> link_port.ZWidth:
    """The Z-width: the (K, B) the impedance law renders passively, and stably against an environment.

    The impedance law around the scenario's inner loop (its own impedance law's, or for
    pid_jtf its torque feedback Q, for pid_dob and pid_kalman the observer's estimate), on the
    grid `stiffness` x `damping`.

    Parameters
    ----------
    scenario : Scenario, str, pathlib.Path or dict
        The joint and its inner loop.
    stiffness : array_like
        K [N m/rad], increasing, >= 0.
    damping : array_like
        B [N m s/rad].
    environment_stiffness, environment_damping : float
        The environment (k_e [N m/rad], b_e [N m s/rad]) of the stability map.
    q, joint : optional
        As in `passivity`.

    Returns
    -------
    jtfsim.linear.link_port.ZWidth
        ``passive`` and ``stable`` maps (one row per B), ``passive_limit`` and ``stable_limit``
        (per B the largest K of the region from the least K on, by bisection).

    Examples
    --------
    >>> w = z_width({"actuator": {"time_constant_s": 1e-6, "delay_s": 0.0}}, [0.0, 1500.0], [0.0])
    >>> bool(900 < w.passive_limit[0] < 1000)  # Colgate & Brown: 2 b/dt = 1000 N m/rad for b = 0.5
    True
    """
    s = one_joint(load_scenario(scenario), joint, "z_width")
    k, b = (np.atleast_1d(np.asarray(x, float)) for x in (stiffness, damping))
    if k.size == 0 or b.size == 0 or not (np.all(np.isfinite(k)) and np.all(np.isfinite(b))):
        raise JtfsimError("stiffness, damping: expected finite numbers (at least one each)")
    if k.min() < 0 or np.any(np.diff(k) <= 0):
        raise JtfsimError("stiffness: expected increasing values >= 0 [N m/rad]")
    laws = link_port.impedance_laws(s, None if q is None else torque_filter_of(s, q))
    return link_port.z_width(
        joint_parameters(s), laws, k, b, float(environment_stiffness), float(environment_damping)
    )
