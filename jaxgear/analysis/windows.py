"""Integration windows of the steady-state sweeps, chosen from the physics of the train.

Fixed-step classical RK4 with the step tied to the input-shaft angle,
``h = 2 pi / (w1 N_rev)``, ``N_rev = steps_per_cycle * max(Z1, Ze)`` steps per
revolution, integrated in blocks of ``N_rev / BLOCKS_PER_REV`` steps.

Windows (:func:`choose_windows`) come from the physics: settle for a number of the
slowest gear-mode decay times ``1 / (zeta_i w_i)`` at the highest speed of the grid;
measure over whole fundamental periods tau_f = 2 pi / (w1 GCD(Z1, Z1 Z3/Z2, Ze))
(docs/model.md 8) when tau_f is at most ``max_measure_revs`` revolutions, otherwise over
``max_measure_revs`` revolutions (for the paper's Ze = 12, tau_f = 20.5 revolutions;
8 revolutions hold the rms of the linear response within 0.4%).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._errors import ParameterError, check_positive, check_speed
from ..model.coupled.train import CoupledTrain
from ..model.graph import GearTrain, as_train
from ..model.params import Drivetrain
from .coupled_modes import coupled_modes
from .modes import modes

#: Excitations are evaluated in blocks of steps_per_rev / BLOCKS_PER_REV steps.
BLOCKS_PER_REV = 8

#: Largest w_max h (rad per step) that :func:`choose_windows` lets the highest natural
#: frequency take at the lowest speed: classical RK4 is stable for w h < 2.83 on the
#: imaginary axis; 2.5 leaves a margin for the stiffness variation and the contact.
MAX_STEP_ANGLE = 2.5


@dataclass(frozen=True)
class Windows:
    """Integration windows of a sweep (all counts are per speed).

    Attributes:
        steps_per_rev: RK4 steps per input revolution.
        start_revs: settle revolutions from the initial state (first speed, or every
            speed of a parallel sweep).
        settle_revs: settle revolutions after each speed change in a continuation.
        measure_revs: revolutions over which the metrics are taken.
        note: how they were chosen. Not part of equality: windows are static data of the
            compiled integrators, and a note that differs only in a quoted decay time (a
            calibrated stiffness, another design) must not compile them again.
    """

    steps_per_rev: int
    start_revs: int
    settle_revs: int
    measure_revs: float
    note: str = field(default="", compare=False)

    @property
    def start_blocks(self):
        return int(self.start_revs * BLOCKS_PER_REV)

    @property
    def settle_blocks(self):
        return int(self.settle_revs * BLOCKS_PER_REV)

    @property
    def measure_blocks(self):
        return max(1, int(round(self.measure_revs * BLOCKS_PER_REV)))


def check_rpm_grid(rpm) -> np.ndarray:
    """``rpm`` (rev/min) as a non-empty float64 array of valid speeds, shape (S,).

    Raises:
        ParameterError: empty, or a speed that is not finite and positive.
    """
    rpm = np.atleast_1d(np.asarray(rpm, float))
    if rpm.size == 0:
        raise ParameterError("rpm is empty: the speed range holds no speed")
    check_speed("rpm", rpm)
    return rpm


def _kept_modes(system):
    """The modes the integration carries: the torsional model's, or the kept modal
    coordinates of a coupled train (:mod:`jaxgear.model.coupled.form`)."""
    if isinstance(system, CoupledTrain):
        md = coupled_modes(system)
        keep = slice(0, system.modal_count)
        return type("KeptModes", (), {"frequencies_hz": np.asarray(md.frequencies_hz)[keep],
                                      "damping_ratios": np.asarray(md.damping_ratios)[keep]})
    return modes(system)


def choose_windows(system: Drivetrain | GearTrain, rpm, *, steps_per_cycle: int = 16,
                   settle_time_constants: float = 6.0, start_time_constants: float = 10.0,
                   max_measure_revs: float = 8.0, measure_revs: float | None = None) -> Windows:
    """Windows from the physics of ``system`` over the speed grid ``rpm`` (rev/min).

    The steps per revolution are raised above ``steps_per_cycle`` where the highest
    natural frequency f_max would otherwise take more than :data:`MAX_STEP_ANGLE` rad
    per step at the lowest speed (RK4's stability limit; stiff planet modes need it):
    ``2 pi f_max h <= 2.5`` with ``h = 60 / (rpm_min steps_per_rev)``. Such a mode is
    stable but damped by the integrator; ask for more ``steps_per_cycle`` to resolve it.

    Args:
        steps_per_cycle: RK4 steps per period of the fastest fundamental excitation
            (mesh 1 at Z1 or the ripple at Ze per revolution).
        settle_time_constants: continuation settle, in slowest gear-mode decay times
            ``1 / (zeta_i w_i)`` at the highest speed.
        start_time_constants: settle from an initial state, in the same unit.
        max_measure_revs: cap on the measuring window (revolutions).
        measure_revs: force the measuring window (revolutions).
    """
    rpm = check_rpm_grid(rpm)
    if steps_per_cycle < 4:
        raise ParameterError(f"steps_per_cycle = {steps_per_cycle}: need at least 4")
    ze = float(np.asarray(system.motor.ze))
    order = max(max(as_train(system).mesh_orders), ze)
    steps_per_rev = BLOCKS_PER_REV * int(math.ceil(steps_per_cycle * order / BLOCKS_PER_REV))
    m = _kept_modes(system)
    f_max = float(np.max(np.asarray(m.frequencies_hz)))
    need = 2 * math.pi * f_max * 60.0 / float(np.min(rpm)) / MAX_STEP_ANGLE
    raised = ""
    if need > steps_per_rev:
        raised = (f" (raised from {steps_per_rev}: the highest mode, {f_max:.6g} Hz, at most"
                  f" {MAX_STEP_ANGLE:g} rad per step at {float(np.min(rpm)):g} rpm)")
        steps_per_rev = BLOCKS_PER_REV * int(math.ceil(need / BLOCKS_PER_REV))
    sigma = np.asarray(m.damping_ratios) * 2 * np.pi * np.asarray(m.frequencies_hz)
    if not float(np.min(sigma)) > 0:
        j = int(np.argmin(sigma))
        raise ParameterError(f"{getattr(system, 'name', 'the train')}: the mode at"
                             f" {float(np.asarray(m.frequencies_hz)[j]):.6g} Hz has no damping (damping ratio"
                             f" {float(np.asarray(m.damping_ratios)[j]):.3g}), so a sweep's transients never"
                             " decay: give [damping] alpha (1/s) or beta (s), or bearing dampers")
    tau = 1.0 / float(np.min(sigma))                      # slowest decay time (s)
    rev_time = 60.0 / float(np.max(rpm))                  # shortest revolution (s)
    settle = max(1, int(math.ceil(settle_time_constants * tau / rev_time)))
    start = max(settle, int(math.ceil(start_time_constants * tau / rev_time)))
    try:
        f_order = float(system.fundamental_order(ze))
        tau_f_revs = 1.0 / f_order if f_order > 0 else math.inf
    except (ValueError, ZeroDivisionError):
        tau_f_revs = math.inf
    if measure_revs is None:
        if tau_f_revs <= max_measure_revs:
            measure_revs = tau_f_revs * max(1, math.floor(max_measure_revs / tau_f_revs))
            how = f"{measure_revs / tau_f_revs:.0f} fundamental period(s) tau_f = {tau_f_revs:g} rev"
        else:
            measure_revs = max_measure_revs
            how = f"capped at {max_measure_revs:g} rev (tau_f = {tau_f_revs:g} rev)"
    else:
        check_positive("measure_revs", measure_revs, "rev")
        how = f"{measure_revs:g} rev as asked (tau_f = {tau_f_revs:g} rev)"
    note = (f"{steps_per_rev} RK4 steps/rev{raised}; decay time {tau * 1e3:.2f} ms; settle {settle} rev"
            f" per speed ({start} rev from the initial state); measure {how}")
    measure_revs = max(1, round(measure_revs * BLOCKS_PER_REV)) / BLOCKS_PER_REV
    return Windows(steps_per_rev=steps_per_rev, start_revs=start, settle_revs=settle,
                   measure_revs=float(measure_revs), note=note)
