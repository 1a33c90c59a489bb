"""Torque schedules of the drive-regen transients (paper Sec. 4, Eq. 10): a :class:`Scenario`
of mean motor torques with one or two reversals, and the systems whose :class:`jaxgear.Motor`
runs each segment of it."""

from __future__ import annotations

import math

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, check_finite
from ..model.graph import GearTrain
from ..model.params import Drivetrain


class Scenario(eqx.Module):
    """A schedule of mean motor torques with one or two reversals (Eq. 10).

    The mean torque is ``torques[0]`` for ``t < times[0]``, goes linearly to
    ``torques[1]`` over ``[times[0], times[0] + ramp]`` and, when a third torque is
    given, to ``torques[2]`` over ``[times[1], times[1] + ramp]``. The ripple of
    Eq. (1) multiplies the running mean torque, so its amplitude follows the
    reversal: ``Te = T(t) (1 + That sin(w_e t))`` as in Eq. (10).

    Attributes:
        torques: mean torques (N m), 2 or 3 values, none zero, each of the opposite
            sign to the one before (drive > 0, regen < 0).
        times: reversal instants t* (s), one fewer than ``torques``, ascending, at
            least ``ramp`` apart.
        ramp: reversal duration (s); 0 for the step of Eq. (10).
        ripple: ripple ratio That = Ta/Tbar of the first harmonic, or None to keep
            the system's ripple.
    """

    torques: tuple
    times: tuple
    ramp: float = 0.0
    ripple: float | None = None

    def __check_init__(self):
        if len(self.torques) not in (2, 3) or len(self.times) != len(self.torques) - 1:
            raise ParameterError(
                f"scenario.torques = {self.torques}, scenario.times = {self.times}: give 2 or 3"
                " torques and one reversal time fewer")
        for i, tq in enumerate(self.torques):
            check_finite(f"scenario.torques[{i}]", tq, "N m")
            if float(tq) == 0.0:
                raise ParameterError(f"scenario.torques[{i}] = 0.0 N m: a flank needs a load")
        for i in range(1, len(self.torques)):
            if np.sign(float(self.torques[i])) == np.sign(float(self.torques[i - 1])):
                raise ParameterError(
                    f"scenario.torques = {tuple(float(t) for t in self.torques)} N m: each torque must"
                    " have the opposite sign of the one before (a reversal)")
        for i, ts in enumerate(self.times):
            check_finite(f"scenario.times[{i}]", ts, "s")
        r = float(self.ramp)
        if not math.isfinite(r) or r < 0:
            raise ParameterError(f"scenario.ramp = {r!r} s: must be finite and non-negative")
        if len(self.times) == 2 and float(self.times[1]) < float(self.times[0]) + r:
            raise ParameterError(
                f"scenario.times[1] = {float(self.times[1])!r} s: the second reversal must come after"
                f" the first is complete, at t* + ramp = {float(self.times[0]) + r!r} s")
        if self.ripple is not None:
            v = float(self.ripple)
            if not math.isfinite(v) or v < 0:
                raise ParameterError(f"scenario.ripple = {v!r}: must be finite and non-negative")

    @property
    def flank_signs(self) -> tuple:
        """+1 (drive flank) or -1 (coast flank) carrying each torque of the schedule."""
        return tuple(int(np.sign(float(t))) for t in self.torques)

    def phases(self, t_end: float) -> list[tuple[float, float, int, int]]:
        """(t*, end of its window, old flank sign, new flank sign) for each reversal (s)."""
        times = [float(t) for t in self.times] + [float(t_end)]
        s = self.flank_signs
        return [(times[i], times[i + 1], s[i], s[i + 1]) for i in range(len(self.times))]


def reversal(drive_torque: float, regen_torque: float, t_star: float, *, ramp: float = 0.0,
             ripple: float | None = None) -> Scenario:
    """One torque reversal at ``t_star`` (s): a step (Eq. 10) or a ramp of ``ramp`` s.

    Drive-to-regen is ``drive_torque > 0 > regen_torque`` (N m); regen-to-drive is the
    other way round (``reversal(-200, 200, t)``).

    Example:
        >>> reversal(200.0, -200.0, 0.05)                 # Fig. 13, step
        >>> reversal(200.0, -200.0, 0.05, ramp=5e-3)      # a 5 ms controller ramp
    """
    return Scenario(torques=(float(drive_torque), float(regen_torque)), times=(float(t_star),),
                    ramp=float(ramp), ripple=ripple)


def drive_regen_drive(drive_torque: float, regen_torque: float, t_star: float, t_back: float, *,
                      ramp: float = 0.0, ripple: float | None = None) -> Scenario:
    """Drive, regen from ``t_star``, drive again from ``t_back`` (s): two reversals (Eq. 10 twice)."""
    return Scenario(torques=(float(drive_torque), float(regen_torque), float(drive_torque)),
                    times=(float(t_star), float(t_back)), ramp=float(ramp), ripple=ripple)


def with_ripple(system: Drivetrain | GearTrain, ripple: float | None) -> Drivetrain | GearTrain:
    """``system`` with a single-harmonic ripple ratio That (phase kept), or unchanged if None."""
    if ripple is None:
        return system
    phase = jnp.atleast_1d(system.motor.ripple_phase)[:1]
    return eqx.tree_at(lambda s: (s.motor.ripple, s.motor.ripple_phase), system,
                       (jnp.array([float(ripple)]), phase))


def segment_system(system: Drivetrain | GearTrain, scenario: Scenario, index: int) -> Drivetrain | GearTrain:
    """The system whose :class:`Motor` runs reversal ``index`` of ``scenario`` (Eq. 10).

    ``torque = torques[index]``, ``regen_torque = torques[index + 1]``,
    ``t_star = times[index]``, ``ramp = scenario.ramp``; the ripple set by the scenario.
    """
    return _with_schedule(with_ripple(system, scenario.ripple), scenario.torques[index],
                          scenario.torques[index + 1], scenario.times[index], scenario.ramp)


def steady_system(system: Drivetrain | GearTrain, torque: float, ripple: float | None = None) -> Drivetrain | GearTrain:
    """``system`` at constant mean torque ``torque`` (N m): no reversal (t* = inf)."""
    return _with_schedule(with_ripple(system, ripple), torque, torque, float("inf"), 0.0)


def _with_schedule(system, torque, regen_torque, t_star, ramp):
    # 0-d arrays, not Python floats: jit then traces them, and runs that differ only
    # in the schedule share one compilation
    vals = tuple(jnp.asarray(float(v), float) for v in (torque, regen_torque, t_star, ramp))
    return eqx.tree_at(
        lambda s: (s.motor.torque, s.motor.regen_torque, s.motor.t_star, s.motor.ramp), system, vals)
