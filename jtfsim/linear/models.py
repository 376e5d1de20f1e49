"""The linear models as python-control objects: the sampled closed loop and the PID loop.

python-control is imported inside the functions (about a second): analysis of poles and
boundaries (`sampled.py`) needs none of it.
"""

from __future__ import annotations

from jtfsim.controller import DiscreteFilter
from jtfsim.linear import loop, sampled
from jtfsim.plant import parameters
from jtfsim.scenario import Scenario


def closed_loop_system(
    scenario: Scenario, torque_filter: DiscreteFilter | None, load_inertia: float | None = None, *, law=None
):
    """The exact sampled closed loop as a discrete ``control.StateSpace`` with named signals."""
    import control

    p = parameters.joint_parameters(scenario, load_inertia)
    lp = loop.sampled_loop(p, sampled.law_realisation(scenario, torque_filter, law))
    return control.ss(
        lp.a,
        lp.b,
        lp.c,
        lp.d,
        lp.dt,
        inputs=list(lp.inputs),
        outputs=list(lp.outputs),
        states=list(lp.states),
        name=scenario.name.replace(".", "_"),  # python-control reserves '.' in system names
    )


def pid_loop_system(scenario: Scenario):
    """L(z) = C(z) H M broken at the PID output, input ``error``, output ``theta``."""
    import control

    return control.ss(sampled.pid_loop(scenario), inputs="error", outputs="theta", name="pid_loop")
