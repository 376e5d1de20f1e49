"""The motor's and the bearing's torques on the rotor: cogging, torque ripple, Stribeck friction.

- Cogging ``sum A sin(n theta + phi)`` is MuJoCo's own: one passive ``dcmotor`` actuator per
  harmonic (no control input, no electrical branch: ``motorconst`` 0), whose ``cogging`` is
  exactly ``A sin(n theta + phi)`` evaluated in C at every physics step, in both engines and
  in ``mujoco.batch``. It equals the per-step term ``qfrc_applied = A sin(n theta + phi)``
  bit for bit (tests/test_rotor_effects.py).
- Ripple ``tau_a sum f sin(n theta + phi)`` depends on the delivered torque tau_a, which no
  native element multiplies by a position map: a per-step term from the rotor angle and
  the actuator's state at the step (the effect seam's ``torque_at``).
- Friction ``-F(omega) sat(omega/omega_r)``, ``F = F_c + (F_s - F_c) exp(-(omega/v_s)^2)``:
  a per-step term. MuJoCo's joint ``frictionloss`` is exact Coulomb friction but has no
  Stribeck rise and a soft constraint's own regularisation; dcmotor's ``lugre`` adds a
  bristle state whose stiffness sets its own stiff time scale. The linear band
  ``|omega| < omega_r`` replaces the sign function's jump by a slope F_s/omega_r that the
  physics step resolves (the scenario checks h F_s/(omega_r J_r) <= 1), so a reversal
  cannot make the held torque chatter or grow; outside the band the curve is exact.

Every one of them is nonlinear for the linear analysis; `jtfsim analyze` reports each
harmonic's frequency and predicted attenuation instead (jtfsim.linear.harmonics).
"""

from __future__ import annotations

import math

import mujoco

from jtfsim.plant.effect_base import Effect, UnitNames
from jtfsim.registry import EFFECTS
from jtfsim.scenario.effects import Cogging, Friction, Ripple

# the kinds of jtfsim.sim.compiled_effects' kernel (its FRICTION, RIPPLE and COGGING)
FRICTION_KERNEL, RIPPLE_KERNEL, COGGING_KERNEL = 1, 2, 3


def _harmonic_sum(harmonics: tuple[tuple[int, float, float], ...], theta: float) -> float:
    total = 0.0
    for n, weight, phase in harmonics:
        total += weight * math.sin(n * theta + phase)
    return total


@EFFECTS.add("cogging", section=Cogging)
class CoggingEffect(Effect):
    """Cogging torque on the rotor: MuJoCo's dcmotor cogging, one passive actuator per harmonic."""

    name = "cogging"
    channels = ("cogging_torque",)
    nonlinear = True

    def __init__(self, section):
        self.harmonics = tuple((h.periods_per_rev, h.amplitude, h.phase_rad) for h in section.harmonics)

    def edit(self, spec: mujoco.MjSpec, names: UnitNames) -> None:
        no_input = int(mujoco.mjtCtrlInput.mjINPUT_NONE)
        for i, (n, amplitude, phase) in enumerate(self.harmonics):
            actuator = spec.add_actuator()
            actuator.name, actuator.target = f"cogging_{i}{names.suffix}", names.rotor
            actuator.trntype = mujoco.mjtTrn.mjTRN_JOINT
            # passive (no input), no electrical branch (K = 0; R must still be positive)
            actuator.set_to_dcmotor(motorconst=[0.0, 0.0], resistance=1.0, cogging=[amplitude, n, phase], ctrlspec=no_input)

    def torque(self, theta: float) -> float:
        """The cogging torque at rotor angle theta [N m] (what the dcmotor actuators apply)."""
        return _harmonic_sum(self.harmonics, theta)

    def log(self, theta: float, omega: float) -> tuple[float, ...]:
        return (self.torque(theta),)

    def channel_terms(self) -> tuple[int, tuple[float, ...]] | None:
        if type(self) is not CoggingEffect:  # a subclass may change the channel: the Python path
            return None
        return COGGING_KERNEL, tuple(x for harmonic in self.harmonics for x in harmonic)


@EFFECTS.add("ripple", section=Ripple)
class RippleEffect(Effect):
    """Torque ripple proportional to the delivered torque, at every physics step."""

    name = "ripple"
    steps_torque = True
    channels = ("ripple_torque",)
    nonlinear = True

    def __init__(self, section):
        self.harmonics = tuple((h.periods_per_rev, h.fraction, h.phase_rad) for h in section.harmonics)

    def torque_at(self, theta: float, omega: float, tau_a: float) -> float:
        return tau_a * _harmonic_sum(self.harmonics, theta)

    def kernel_terms(self) -> tuple[int, tuple[float, ...]] | None:
        if type(self) is not RippleEffect:  # a subclass may change the torque: the Python path
            return None
        return RIPPLE_KERNEL, tuple(x for harmonic in self.harmonics for x in harmonic)

    def log_at(self, theta: float, omega: float, tau_a: float) -> tuple[float, ...]:
        return (self.torque_at(theta, omega, tau_a),)

    def channel_terms(self) -> tuple[int, tuple[float, ...]] | None:
        return self.kernel_terms()  # its channel is its torque


@EFFECTS.add("friction", section=Friction)
class FrictionEffect(Effect):
    """Stribeck bearing friction on the rotor, regularised in a linear band about zero speed."""

    name = "friction"
    steps_torque = True
    channels = ("friction_torque",)
    nonlinear = True

    def __init__(self, section):
        self.coulomb, self.static = section.coulomb, section.static
        self.stribeck, self.band = section.stribeck_velocity, section.regularisation_velocity

    def level(self, omega: float) -> float:
        """F(omega) = F_c + (F_s - F_c) exp(-(omega/v_s)^2): the friction's magnitude while sliding [N m]."""
        return self.coulomb + (self.static - self.coulomb) * math.exp(-((omega / self.stribeck) ** 2))

    def rotor_torque(self, theta: float, omega: float) -> float:
        slide = omega / self.band
        slide = 1.0 if slide > 1.0 else (-1.0 if slide < -1.0 else slide)
        return -self.level(omega) * slide

    def kernel_terms(self) -> tuple[int, tuple[float, ...]] | None:
        if type(self) is not FrictionEffect:  # a subclass may change the torque: the Python path
            return None
        return FRICTION_KERNEL, (self.coulomb, self.static, self.stribeck, self.band)

    def log(self, theta: float, omega: float) -> tuple[float, ...]:
        return (self.rotor_torque(theta, omega),)

    def channel_terms(self) -> tuple[int, tuple[float, ...]] | None:
        return self.kernel_terms()  # its channel is its torque
