"""The tick's rules, written once for both engines (serial `single`, lockstep `lockstep`).

At every control tick k, joint after joint, each in its own arithmetic (floats or lanes):

1. events due at the tick (a payload picked up: `pick_up_tick`, `set_payload` on the run's
   own model);
2. sample each joint at the tick, from the state: its rotor angle and its sensor torque
   (`jtfsim.sim.sensing`), then the sampler's errors;
3. the law, once for every joint (a user's law sees them all; built-in laws each their own);
4. log; the error test, joint after joint: the first joint whose |r - theta| leaves
   `stability.max_error_rad` (or whose angle or command is not finite) ends the run with its
   values, before any command is applied;
5. the commands, each joint's disturbance torque on its link (along the joint), and the
   control period's physics steps (one call, or one per step with the plant effects'
   rotor torques written from the state at each step: `rotor_torques`);
6. the torque limit: a tick with any joint's command on its limit saturates its 0.1 s block,
   and `stability.max_saturated_s` of saturated blocks end the run (a limit cycle).
"""

from __future__ import annotations

from jtfsim.plant.mjcf import set_payload
from jtfsim.scenario import Scenario

__all__ = ["pick_up_tick", "set_payload"]


def pick_up_tick(scenario: Scenario) -> int | None:
    """The tick at which a chain picks its payload up, or None (carried from the start, or no chain)."""
    chain = scenario.chain
    if chain is None or chain.payload.pick_up_s is None:
        return None
    return round(chain.payload.pick_up_s * scenario.controller.rate_hz)

