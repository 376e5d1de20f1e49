"""Linear models for the API, as python-control objects: the sampled loop and the paper's transfer functions."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from jtfsim.api import chains
from jtfsim.api.chains import built_law
from jtfsim.api.designs import continuous_q, torque_filter_of
from jtfsim.api.scenarios import ScenarioLike, check_arguments, load_scenario, one_joint
from jtfsim.errors import JtfsimError
from jtfsim.linear import analysis, contact_edge, models
from jtfsim.plant import transfer


def linearize(scenario: ScenarioLike, q: Any = None, *, load_inertia: float | None = None, law: Any = None):
    """The exact sampled closed loop of a scenario as a discrete ``control.StateSpace``.

    The loop the simulation runs, linearised about the link hanging straight down: the 2-DOF
    PID (reference path C_r(z), feedback path C(z)), positive torque feedback through Q(z),
    the command held over each tick, the actuator lag and its delay (the fractional part by
    state augmentation, no Padé), rotor, sensor spring and link sampled exactly. The torque
    limit and the encoder quantum are left out.

    On a chain (``mechanism: {type: chain}``) it is the mechanism's loop at its start
    configuration (`jtfsim.linear.mechanism`: MuJoCo's linearised physics step, each joint's
    delay restored exactly, closed through every joint's law or `law` over all joints), with
    inputs ``r_1`` .. ``r_N`` and outputs ``theta_1`` .. ``theta_N``: the loop `jtfsim analyze`
    reports; `q` and `load_inertia` do not apply.

    Parameters
    ----------
    scenario : Scenario, str, pathlib.Path or dict
        The loop to linearise (anything `load_scenario` accepts).
    q : optional
        The torque filter Q. None (default): the scenario's own, exactly what `simulate` runs
        (an H-infinity Q from the design cache). Else a number, a `Design`, a continuous
        python-control system (discretised by Tustin, as the controller does) or a discrete
        one at the control period.
    load_inertia : float, optional
        Replace the load inertia [kg m^2] (the payload moves along the link, so gravity's
        stiffness m g r follows).
    law : object, optional
        A user's control law (see `simulate`) instead of the scenario's: its
        ``realisation(dt)`` is closed with the plant (then `q` is not used).

    Returns
    -------
    control.StateSpace
        Discrete, ``dt`` the control period [s]. Inputs: ``r`` (reference [rad]), ``tau_ext``
        (external torque on the link [N m], held over the tick), ``sensor_noise`` (added to the
        sampled tau_s [N m]). Outputs at the tick: ``theta``, ``theta_link`` [rad], ``tau_s``,
        ``tau_s_measured``, ``u`` (the command), ``tau_d`` (actuator output) [N m], ``error``
        (r - theta [rad]). ``sys["theta", "r"]`` selects one channel; ``control.poles``,
        ``forced_response``, ``bode_plot`` and ``stability_margins`` work on it directly.

    Raises
    ------
    JtfsimError
        A scenario that cannot be built, a `q` of the wrong kind or sample period, a `law`
        with no linear realisation, or a link that starts on its wall's edge (there the loop is
        piecewise linear: `analyze` reports both sides, docs/contact.md).

    Examples
    --------
    >>> import control
    >>> sys = linearize({"controller": {"torque_feedback": "unity"}}, load_inertia=1.2)
    >>> bool(max(abs(control.poles(sys))) > 1)  # unity gain at 1.2 kg m^2 is unstable
    True
    """
    check_arguments(load_inertia=load_inertia)
    s = load_scenario(scenario)
    if s.chain is not None:
        return chains.chain_system(s, q, load_inertia, law)
    contact_edge.refuse_edge(s, "linearize")
    built = built_law(s, law)
    return models.closed_loop_system(s, None if built else torque_filter_of(s, q), load_inertia, law=built)


def pid_loop(scenario: ScenarioLike, *, joint: int | None = None):
    """The paper's position loop L(z) = C(z) H M broken at the error (input the error, output theta),
    as a discrete ``control.StateSpace``.

    Sampled PID C(z), hold, exact delay, actuator lag and the rigid rotor M = 1/(J_r s^2 + b s):
    the loop whose margins `jtfsim analyze` prints.

    Parameters
    ----------
    scenario : Scenario, str, pathlib.Path or dict
        Its PID, actuator, rotor and control rate are used.
    joint : int, optional
        On a chain, the joint (1, 2, ...) whose loop to give (its own PID, actuator and rotor).

    Returns
    -------
    control.StateSpace
        Input ``error`` [rad], output ``theta`` [rad], ``dt`` the control period [s].

    Examples
    --------
    >>> import control
    >>> # "frd": the default method would warn that its polynomial form is inaccurate here and fall back to it
    >>> gm, pm, *_ = control.stability_margins(pid_loop({}), method="frd")
    >>> round(float(pm))  # docs/model.md §3: about 38 degrees
    38
    """
    return models.pid_loop_system(one_joint(load_scenario(scenario), joint, "pid_loop"))


def sampled_loop(scenario: ScenarioLike, q: Any = None, *, load_inertia: float | None = None, law: Any = None):
    """The loop the simulation runs as discrete python-control objects: the loop, S_t(z), S_d(z), L(z).

    Sampled exactly at the control period (hold, exact delay, no Padé), as `linearize`; these
    are the models behind `jtfsim analyze` and the figures' model curves, where
    `transfer_functions` gives the paper's continuous approximations of them.

    Parameters
    ----------
    scenario : Scenario, str, pathlib.Path or dict
        The loop (anything `load_scenario` accepts).
    q : optional
        The torque filter, as in `linearize` (None: the scenario's own).
    load_inertia : float, optional
        Replace the load inertia [kg m^2].
    law : object, optional
        A user's control law with a ``realisation(dt)`` (then `q` is not used; S_d and L are
        the scenario's PID's).

    Returns
    -------
    jtfsim.linear.discrete_models.SampledModels
        ``loop`` (``control.StateSpace``; inputs ``r`` [rad], ``tau_ext`` the link torque,
        ``tau_rotor`` a torque on the rotor, ``sensor_noise`` [N m]; outputs ``theta`` [rad],
        ``tau_s``, ``u`` [N m], ``error`` [rad]); ``S_t`` = theta/tau_s under a link torque and
        ``S_d``, the same with no torque feedback (``control.TransferFunction``); ``L`` =
        C(z) H M broken at the error, whose ``control.margin`` is `jtfsim analyze`'s. All
        discrete, ``dt`` the control period [s].

    Examples
    --------
    >>> import control
    >>> m = sampled_loop({"controller": {"torque_feedback": "unity"}})
    >>> m.loop.dt, m.loop.input_labels
    (0.001, ['r', 'tau_ext', 'tau_rotor', 'sensor_noise'])
    >>> round(float(control.stability_margins(m.L, method="frd")[1]))  # analyze's phase margin [deg]
    38
    """
    from jtfsim.linear import discrete_models

    check_arguments(load_inertia=load_inertia)
    s = load_scenario(scenario)
    contact_edge.refuse_edge(s, "sampled_loop")
    built = built_law(s, law)
    return discrete_models.sampled_models(s, None if built else torque_filter_of(s, q), load_inertia, law=built)


@dataclass(frozen=True)
class PaperTransferFunctions:
    """The paper's continuous transfer functions of one scenario: continuous approximations
    (no hold, a Padé delay) of the sampled loop the simulation runs (`sampled_loop`).

    M = theta/tau_n, the rotor (eq. 7); H = tau_d/u, the actuator with a Padé delay; C, the
    continuous PID; Q, the torque filter; S_d = -M/(1 + C H M), the disturbance sensitivity
    of the position loop (eq. 3); chi = H Q - 1 (eq. 4); S_t = theta/tau_s = -S_d chi, the
    disturbance sensitivity with torque feedback (the paper's eq. 8 defines S_t = theta/tau_s
    and writes S_d chi: with its own eq. 3 the sign is lost there; docs/model.md §1); Lambda = tau_s/tau_n, the rotor-load transfer
    function (eq. 9).

    Attributes
    ----------
    M : control.TransferFunction
        theta/tau_n, the rotor (eq. 7).
    H : control.TransferFunction
        tau_d/u, the actuator: first-order lag, Padé delay.
    C : control.TransferFunction
        The continuous PID, u/(r - theta).
    Q : control.TransferFunction
        The torque filter, from tau_s to the torque added to the command.
    S_d : control.TransferFunction
        -M/(1 + C H M), the position loop's disturbance sensitivity (eq. 3).
    chi : control.TransferFunction
        H Q - 1 (eq. 4).
    S_t : control.TransferFunction
        theta/tau_s = -S_d chi, the disturbance sensitivity with torque feedback (eq. 8).
    Lambda : control.TransferFunction
        tau_s/tau_n, the rotor-load transfer function (eq. 9).
    """

    M: Any
    H: Any
    C: Any
    Q: Any
    S_d: Any
    chi: Any
    S_t: Any
    Lambda: Any


def transfer_functions(
    scenario: ScenarioLike,
    q: Any = None,
    *,
    load_inertia: float | None = None,
    pade_order: int = 3,
    joint: int | None = None,
) -> PaperTransferFunctions:
    """The paper's continuous transfer functions M, H, C, Q, S_d, chi, S_t and Lambda: continuous approximations.

    Continuous-time, as the paper writes them: no hold, the delay as a Padé approximant (a
    python-control object cannot hold an exact delay). They approximate the loop the
    simulation runs, and differ from it: on the default joint C H M's margins are 12.6 dB /
    41.5 deg against the sampled loop's 10.2 dB / 37.8 deg, and with unity feedback S_t lies up
    to 2.9 dB from the sampled S_t(z) below 400 Hz. For the loop the simulation runs, exact delay and sampling included, use
    `sampled_loop` (S_t(z), S_d(z), L(z)) or `linearize`.

    Parameters
    ----------
    scenario : Scenario, str, pathlib.Path or dict
        The joint and its controller.
    q : optional
        Q(s): None (default) the scenario's own (an H-infinity Q from the design cache), a
        number, a `Design` or a continuous python-control system.
    load_inertia : float, optional
        Replace the load inertia [kg m^2] in Lambda.
    pade_order : int, optional
        Order of the delay's Padé approximant in H (default 3, as the synthesis uses).
    joint : int, optional
        On a chain, the joint (1, 2, ...) to answer for: its own scenario (`Scenario.joint`),
        the load behind its sensor at the start configuration.

    Returns
    -------
    PaperTransferFunctions
        Attributes ``M, H, C, Q, S_d, chi, S_t, Lambda``; units: M and S_d, S_t rad/(N m),
        Lambda, H, chi and Q N m/N m, C N m/rad. Each is named (``tf.S_t.name == "S_t"``) and
        has named signals, input -> output: M tau_n -> theta, H u -> tau_d, C error -> u,
        Q tau_s -> u_q, S_d and S_t tau_s -> theta, chi tau_s -> tau_n, Lambda tau_n -> tau_s
        (tau_n = tau_d - tau_s, the net torque on the rotor).

    Raises
    ------
    JtfsimError
        A scenario that cannot be built, a discrete `q`, or a link that starts on its wall's edge
        (Lambda is the free link's one way and has k_e the other: docs/contact.md).

    Examples
    --------
    >>> import numpy as np
    >>> tf = transfer_functions({"controller": {"torque_feedback": "unity"}})
    >>> bool(abs(tf.chi(2j * np.pi * 1.0)) < 0.1)  # H Q - 1 is small well below the actuator's band
    True
    """
    import control

    check_arguments(load_inertia=load_inertia, pade_order=pade_order)
    s = one_joint(load_scenario(scenario), joint, "transfer_functions")
    contact_edge.refuse_edge(s, "transfer_functions")  # Lambda: the free link one way, k_e on it the other
    num, den = continuous_q(s, q)
    h = transfer.actuator_tf(s, pade_order)
    qs = control.tf(num, den)
    s_d = transfer.sensitivity_tf(s, pade_order)
    chi = h * qs - 1
    made = {
        "M": transfer.rotor_tf(s),
        "H": h,
        "C": transfer.pid_continuous(s),
        "Q": qs,
        "S_d": s_d,
        "chi": chi,
        "S_t": -s_d * chi,
        "Lambda": transfer.load_tf(s, load_inertia),
    }
    return PaperTransferFunctions(
        **{
            key: control.tf(sys, inputs=SIGNALS[key][0], outputs=SIGNALS[key][1], name=key)
            for key, sys in made.items()
        }
    )


# each transfer function's input and output (docs/model.md §1): tau_n = tau_d - tau_s is the net
# torque on the rotor, u_q = Q tau_s the torque feedback's part of the command
SIGNALS = {
    "M": ("tau_n", "theta"),
    "H": ("u", "tau_d"),
    "C": ("error", "u"),
    "Q": ("tau_s", "u_q"),
    "S_d": ("tau_s", "theta"),
    "chi": ("tau_s", "tau_n"),
    "S_t": ("tau_s", "theta"),
    "Lambda": ("tau_n", "tau_s"),
}


class Analysis(dict):
    """The report of `analyze`: the JSON of ``jtfsim analyze`` as a dict, which a notebook shows
    as a table with the largest closed-loop pole against load inertia (`plot`)."""

    def __init__(self, report: dict[str, Any], scenario, torque_filter, inertia_range, built_law) -> None:
        super().__init__(report)
        self._loop = (scenario, torque_filter, tuple(inertia_range), built_law)

    def plot(self):
        """The largest closed-loop pole magnitude against load inertia, the transitions marked.

        Returns
        -------
        matplotlib.figure.Figure

        Raises
        ------
        JtfsimError
            The analysis of a user's law (only the scenario's own law is drawn).
        """
        from jtfsim.plots import analysis as analysis_plots

        scenario, torque_filter, inertia_range, built_law = self._loop
        if built_law is not None:
            raise JtfsimError("plot: an analysis of a user's law has no figure (the scenario's own law has)")
        return analysis_plots.stability_vs_inertia(scenario, torque_filter, inertia_range, self["critical_load_inertia"])

    def _repr_html_(self) -> str:
        """A notebook's view: stability, the dominant pole, the margins, the transitions, the figure."""
        from jtfsim.plots import inline

        margins = self.get("pid_margins") or {}
        transitions = "; ".join(
            f"becomes {t['becomes']} at {t['load_inertia']:.4g} kg m²" for t in self.get("critical_load_inertia", [])
        )
        rows = [
            ("stable", self.get("stable")),
            ("largest pole |z|", self.get("max_pole_magnitude")),
            ("dominant frequency [Hz]", self.get("dominant_frequency_hz")),
            ("growth rate [1/s]", self.get("growth_rate_per_s")),
            ("PID gain margin [dB]", margins.get("gain_margin_db")),
            ("PID phase margin [°]", margins.get("phase_margin_deg")),
            ("load-inertia transitions", transitions or "none in the range"),
        ]
        figure = None if self._loop[3] is not None else self.plot()
        return inline.card(f"Analysis: {self._loop[0].name}", rows, figure)


def analyze(
    scenario: ScenarioLike,
    q: Any = None,
    inertia_range: tuple[float, float] = analysis.DEFAULT_RANGE,
    grid_points: int = 60,
    *,
    law: Any = None,
) -> Analysis:
    """The linear report of `jtfsim analyze`: stability, dominant pole, PID margins, load boundaries.

    Parameters
    ----------
    scenario : Scenario, str, pathlib.Path or dict
        The loop to analyse.
    q : optional
        The torque filter, as in `linearize` (None: the scenario's own).
    inertia_range : (float, float), optional
        Load inertias searched for stability transitions [kg m^2], default (0.05, 5.0).
    grid_points : int, optional
        Log-spaced grid before bisection (default 60).
    law : object, optional
        A user's control law with a ``realisation(dt)`` (see `linearize`).

    Returns
    -------
    Analysis
        A dict: ``stable``, ``max_pole_magnitude``, ``dominant_frequency_hz`` [Hz],
        ``growth_rate_per_s`` [1/s], ``pid_margins`` (``gain_margin_db``,
        ``phase_margin_deg``, ``crossover_hz``...), ``critical_load_inertia`` (a list of
        ``{load_inertia, becomes, dominant_frequency_hz}``): the JSON of ``jtfsim analyze``;
        ``plot()`` draws the largest pole against load inertia.

    Raises
    ------
    JtfsimError
        A scenario that cannot be built or an empty inertia range.

    A link that starts on its wall's edge gets both sides, the free link and the link with the
    wall's k_e and b_e on it, in ``contact_edge``; ``stable`` only if both are, the dominant mode
    the worse side's (docs/contact.md).

    Examples
    --------
    >>> report = analyze({"controller": {"torque_feedback": "unity"}})
    >>> [round(t["load_inertia"], 2) for t in report["critical_load_inertia"]]  # docs/model.md §3
    [1.04]
    """
    check_arguments(inertia_range=inertia_range, grid_points=grid_points)
    s = load_scenario(scenario)
    if s.chain is not None:
        return chains.chain_analysis(s, q, law)
    built = built_law(s, law)
    q_filter = None if built else torque_filter_of(s, q)
    report = analysis.analyze(s, q_filter, tuple(inertia_range), grid_points, law=built)
    return Analysis(report, s, q_filter, inertia_range, built)
