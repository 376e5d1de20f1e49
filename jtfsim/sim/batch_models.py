"""Models in a lockstep batch: which can share a `mujoco.batch.Batch`, and per-simulation fields.

Each scenario may compile to its own model (payload radius, delay, stiffness...): the few
model fields that differ are expanded per simulation (`Batch.expand`; `Batch.set_models` if a
field cannot be). Scenarios whose models differ in layout run as separate batches.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import mujoco
import mujoco.batch
import numpy as np

from jtfsim.plant.mjcf import MechanismModel

_INTEGRATION = mujoco.mjtState.mjSTATE_INTEGRATION


def layout(mechanism: MechanismModel) -> tuple:
    """What must agree for two models to share a Batch and its tick."""
    m = mechanism.model
    sizes = (
        m.nq,
        m.nv,
        m.nu,
        m.nactuator,  # passive actuators (cogging) take no control
        m.na,
        m.nbody,
        m.nsensordata,
        mujoco.mj_stateSize(m, _INTEGRATION),
    )
    units = tuple(
        (u.rotor_qpos, u.rotor_dof, u.link_qpos, u.sensor_dof, u.motor, u.motor_state, u.link_body, u.axis)
        for u in mechanism.joints
    )
    return (mechanism.steps_per_tick, *sizes, units, mechanism.payload_body)


def _model_field(m: mujoco.MjModel, name: str) -> np.ndarray:
    return np.asarray(getattr(m.opt, name[4:])) if name.startswith("opt.") else getattr(m, name)


@functools.cache
def _model_array_names() -> tuple[tuple[str, ...], tuple[str, ...]]:
    """MjModel fields a Batch can expand per simulation, and the other MjModel arrays."""
    expandable = tuple(sorted(mujoco.batch.MODEL_FIELDS))
    probe = mujoco.MjModel.from_xml_string("<mujoco/>")
    others = tuple(
        name
        for name in dir(probe)
        if not name.startswith("_")
        and name not in mujoco.batch.MODEL_FIELDS
        and isinstance(getattr(probe, name, None), np.ndarray)
    )
    return expandable, others


def per_simulation_models(batch: mujoco.batch.Batch, joint_models: Sequence[MechanismModel]) -> None:
    """Run simulation i on joint_models[i]: expand just the fields that differ, else set_models.

    Expanding a few fields (payload position and the constants compiled from it) keeps
    one shared model in cache and steps faster than a model per simulation; both are
    bit-identical to running each model alone. Models compiled from the same MJCF text
    are the same model, so only one of each is compared.
    """
    template = batch.model
    models = [jm.model for jm in joint_models]
    distinct = [jm.model for jm in {jm.xml: jm for jm in joint_models}.values() if jm.model is not template]
    expandable, others = _model_array_names()

    def differs(name: str) -> bool:
        first = _model_field(template, name).tobytes()
        return any(_model_field(m, name).tobytes() != first for m in distinct)

    # any other MjModel array that differs needs a model per simulation
    if any(differs(name) for name in others):
        batch.set_models(list(models))
        return
    for name in expandable:
        if differs(name):
            batch.expand(name)[:] = np.stack([_model_field(m, name) for m in models])
