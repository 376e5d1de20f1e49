"""The sampled loop with every place a signal enters it: reference, link torque, rotor torque, sensor noise.

`jtfsim.linear.loop.sampled_loop` has the reference, the external link torque and the sensor
noise as inputs. A torque on the rotor (cogging, ripple, friction, a disturbance the encoder
should resolve) enters the rotor's equation ``J_r th'' = tau_d - tau_s - b th' + tau_rotor``
instead; held over the tick like the link torque, its column is the hold integral of 1/J_r on
the rotor's rate (a torque that varies within the tick, like cogging, sees the hold's half a
tick less lag; its magnitude is the same to (pi f dt)^2/6). The responses the experiments and the datasheet read off this loop:

- ``theta/tau_s`` under a link torque, the torque sensitivity S_t(z) (what the ramp
  experiment's H1 estimate measures), and the same with no torque feedback, S_d(z);
- ``theta/tau_rotor``, the rotor's angle per unit rotor torque (the datasheet's resolvable
  disturbance).

numpy/scipy only.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from jtfsim.controller import Realisation
from jtfsim.linear.loop import SampledLoop, sampled_loop
from jtfsim.plant.discrete import continuous_plant, hold_integrals
from jtfsim.plant.parameters import JointParameters

INPUTS = ("r", "tau_ext", "tau_rotor", "sensor_noise")
ROTOR_RATE = 1  # the rotor's rate in the plant state (jtfsim.plant.discrete.PLANT_STATES)


def rotor_torque_column(p: JointParameters) -> np.ndarray:
    """How a rotor torque held over one tick moves the sampled plant's state (its plant rows)."""
    a, _, _ = continuous_plant(p)
    column = np.zeros((a.shape[0], 1))
    column[ROTOR_RATE, 0] = 1.0 / p.rotor_inertia
    return hold_integrals(a, column, p.dt)[1]


def full_loop(p: JointParameters, law: Realisation) -> SampledLoop:
    """`sampled_loop` with the rotor torque as a further input (INPUTS order)."""
    loop = sampled_loop(p, law)
    column = np.zeros((loop.a.shape[0], 1))
    rotor = rotor_torque_column(p)
    column[: rotor.shape[0]] = rotor  # the plant states come first, then the delay line and the law
    b = np.hstack([loop.b[:, :2], column, loop.b[:, 2:]])
    d = np.hstack([loop.d[:, :2], np.zeros((loop.d.shape[0], 1)), loop.d[:, 2:]])
    return dataclasses.replace(loop, b=b, d=d, inputs=INPUTS)
