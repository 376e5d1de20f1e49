"""The base of every plant effect (the protocol is described in jtfsim.plant.effects)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco


@dataclass(frozen=True)
class UnitNames:
    """A joint unit's element names in the model: ``rotor``, ``sensor``, ``motor``, ``link`` and
    anything an effect adds, each with the unit's suffix (empty on the one-joint link)."""

    suffix: str

    @property
    def rotor(self) -> str:
        return f"rotor{self.suffix}"

    @property
    def sensor(self) -> str:
        return f"sensor{self.suffix}"

    @property
    def motor(self) -> str:
        return f"motor{self.suffix}"

    @property
    def link(self) -> str:
        return f"link{self.suffix}"


class Effect:
    """The defaults of every effect: it changes nothing (subclasses override what they do)."""

    name = "effect"
    steps_torque = False  # True: rotor_torque is applied at every physics step
    channels: tuple[str, ...] = ()
    nonlinear = False

    @classmethod
    def build(cls, section: Any) -> Effect:
        """The effect of its scenario section (default: the section is the constructor's argument)."""
        return cls(section)

    def for_run(self) -> Effect:
        """The object one run uses: this one, or a fresh copy for an effect with state (at rest)."""
        return self

    def edit(self, spec: mujoco.MjSpec, names: UnitNames) -> None:
        """Change the model spec at compile time, on the joint unit called `names`."""

    def rotor_torque(self, theta: float, omega: float) -> float:
        """Torque on the rotor at the physics step [N m]."""
        return 0.0

    def torque_at(self, theta: float, omega: float, tau_a: float) -> float:
        """Torque on the rotor at the physics step [N m], given also the delivered actuator torque tau_a.

        What the engines call; an effect that depends on tau_a (torque ripple) overrides it.
        """
        return self.rotor_torque(theta, omega)

    def kernel_terms(self) -> tuple[int, tuple[float, ...]] | None:
        """How the compiled per-step path evaluates `torque_at` (jtfsim.sim.compiled_effects), or None."""
        return None

    def channel_terms(self) -> tuple[int, tuple[float, ...]] | None:
        """How the compiled serial run evaluates `log_at` of an effect with one channel
        (jtfsim.sim.compiled_effects), or None."""
        return None

    def log(self, theta: float, omega: float) -> tuple[float, ...]:
        """The values of `channels` at the tick."""
        return ()

    def log_at(self, theta: float, omega: float, tau_a: float) -> tuple[float, ...]:
        """The values of `channels` at the tick, given also tau_a (what the engines call)."""
        return self.log(theta, omega)

    def linear(self, p: Any) -> Any:
        """The joint's linear parameters (`JointParameters`) with this effect's linear part."""
        return p
