"""The sampled loop as discrete python-control objects: the loop, S_t(z), S_d(z) and the PID loop L(z).

What the simulation runs, sampled exactly (hold, exact delay, the plant's matrix exponentials):
the closed loop with every input (`jtfsim.linear.ports`), its torque sensitivity
S_t(z) = theta/tau_s under a link torque, the same with no torque feedback S_d(z), and the
paper's position loop broken at the error, L(z) = C(z) H M (whose margins `jtfsim analyze`
prints). The paper's continuous transfer functions (`jtfsim.plant.transfer`) approximate
these: no hold, a Padé delay. python-control is imported inside the functions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from jtfsim.controller import DiscreteFilter
from jtfsim.linear import ports, sampled
from jtfsim.linear.loop import SampledLoop
from jtfsim.plant.parameters import joint_parameters
from jtfsim.scenario import Scenario

OUTPUTS = ("theta", "tau_s", "u", "error")


@dataclass(frozen=True)
class SampledModels:
    """The sampled loop of one scenario as discrete python-control objects (``dt`` the control period).

    ``loop``: inputs ``r`` [rad], ``tau_ext`` (a torque on the link) [N m], ``tau_rotor`` (a
    torque on the rotor) [N m], ``sensor_noise`` (added to the sampled tau_s) [N m]; outputs
    ``theta`` [rad], ``tau_s``, ``u`` [N m], ``error`` = r - theta [rad]. ``S_t``:
    theta/tau_s under a link torque (the ramp experiment's estimate, Fig. 6's model curve);
    ``S_d``: the same with no torque feedback; ``L``: C(z) H M broken at the error (input
    ``error``, output ``theta``), so ``control.margin(L)`` gives `jtfsim analyze`'s margins.
    S_t and S_d are ratios of two responses of one loop: their poles are the zeros of the
    tau_ext -> tau_s response, and they are meant to be evaluated, not closed in a loop.
    """

    loop: Any
    S_t: Any
    S_d: Any
    L: Any


def _state_space(loop: SampledLoop, name: str):
    import control

    rows = [loop.outputs.index(o) for o in OUTPUTS]
    return control.ss(
        loop.a, loop.b, loop.c[rows], loop.d[rows], loop.dt,
        inputs=list(loop.inputs), outputs=list(OUTPUTS), states=list(loop.states), name=name,
    )


def response_ratio(system, numerator: str, denominator: str, source: str, name: str):
    """(numerator/source) / (denominator/source) of a discrete system as a discrete transfer function.

    Both responses share the loop's poles, so the ratio is the ratio of their zeros' polynomials;
    the gain is matched at one frequency on the unit circle (a quarter of Nyquist).
    """
    import control

    top, bottom = system[numerator, source], system[denominator, source]
    zeros, poles = control.zeros(top), control.zeros(bottom)
    z0 = np.exp(0.25j * np.pi)
    value = complex(top(z0)) / complex(bottom(z0))
    gain = value * np.prod(z0 - poles) / np.prod(z0 - zeros)
    # zeros and poles come in conjugate pairs: the polynomials are real up to rounding
    num, den = np.real(gain.real * np.poly(zeros)), np.real(np.poly(poles))
    return control.tf(num, den, system.dt, inputs=denominator, outputs=numerator, name=name)


def sampled_models(
    scenario: Scenario, torque_filter: DiscreteFilter | None, load_inertia: float | None = None, *, law=None
) -> SampledModels:
    """`SampledModels` of the scenario's law with Q = `torque_filter` (or a built `law`) at its or the given load."""
    from jtfsim.linear.models import pid_loop_system

    p = joint_parameters(scenario, load_inertia)
    name = scenario.name.replace(".", "_")  # python-control reserves '.' in system names
    loop = _state_space(ports.full_loop(p, sampled.law_realisation(scenario, torque_filter, law)), name)
    without = _state_space(ports.full_loop(p, sampled.law_realisation(scenario, None)), f"{name}_no_jtf")
    return SampledModels(
        loop=loop,
        S_t=response_ratio(loop, "theta", "tau_s", "tau_ext", "S_t"),
        S_d=response_ratio(without, "theta", "tau_s", "tau_ext", "S_d"),
        L=pid_loop_system(scenario),
    )
