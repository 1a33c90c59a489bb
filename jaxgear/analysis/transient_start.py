"""Steady states to start a transient from (paper Sec. 4): the static state on the loaded
flank, and a settled steady motion on the lower (no-impact) or the upper (impacting) branch,
reached by kicking the pinion. 3-DOF model; SI units."""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, check_positive, check_speed
from ..model.equations import GearTrainModel, excitation, prepare
from ..model.excitation import rpm_to_rad_s
from ..model.graph import GearTrain, as_train
from ..model.linear_form import static_forces
from ..model.params import Drivetrain
from .metrics import GRAZING_DEPTH, MOTION_NAMES, motion_type
from .scenarios import steady_system
from .simulate import default_sample_rate, simulate

#: Pinion velocity kicks q1' (m/s) tried in turn by :func:`steady_start` to reach the
#: impacting (upper) branch. At 6800 rpm, That = 0.3 (train A, 200 N m, 3-DOF) the
#: first that works is 0.3 m/s with the transient damping and 3 m/s with the steady
#: damping (whose basin is smaller; 1.5 m/s works for some phases of the kick).
DEFAULT_KICKS = (0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 5.0)

#: Default settling time (s) before the recorded history: four time constants of
#: the gear modes with the transient damping (zeta ~ 1.4% at 1.48 kHz: 0.08 s).
DEFAULT_SETTLE_S = 0.3


def excitation_offset(model: GearTrainModel, system: Drivetrain | GearTrain, t, rpm):
    """(o_j(t), o_j'(t)) of every mesh (m, m/s): the offsets ``e_j + eps_j`` of Eqs. (4),
    (6)-(7), so that ``(Q x)_j - o_j = q_j - e_j`` is the argument of the backlash law."""
    w1 = rpm_to_rad_s(jnp.asarray(rpm, float))
    exc = excitation(model, as_train(system), jnp.asarray(t, float), w1)
    return exc.offset, exc.offset_rate


def flank_equilibrium(model: GearTrainModel, system: Drivetrain | GearTrain, rpm: float, t: float = 0.0):
    """Static state on the flank that carries the mean motor torque ``system.motor.torque``.

    ``q_j - e_j(t) = s b_j + Fbar_j / kbar_j`` with ``s = sign(Tbar)`` (drive +1,
    coast -1) and ``Fbar_j`` the static mesh forces (negative for regen), every shaft
    twisted by its static torque, rates equal to those of the offsets (so that the
    mesh dampers are at rest). For a positive torque and NTI this is
    :func:`jaxgear.static_equilibrium` up to the harmonics of q_s. Returns y (SI).
    """
    _need_3dof(model)
    train, form = prepare(model, system)
    tq = float(np.asarray(train.motor.torque))
    sign = 1.0 if tq > 0 else -1.0
    e, er = excitation_offset(model, train, t, rpm)
    o = jnp.concatenate([e + sign * train.half_backlash, jnp.zeros(form.shaft_k.shape[0])])
    _, x = static_forces(train, True, train.motor.torque, o)
    rates = jnp.concatenate([er, jnp.zeros(form.shaft_k.shape[0])])
    v = rates if form.identity_q else jnp.linalg.lstsq(form.q, rates)[0]
    return jnp.concatenate([x, v])


class SteadyStart(eqx.Module):
    """A steady state to start a transient from.

    Attributes:
        y0: state (q1, q2, xi, q1', q2', xi') (m, m, rad, m/s, m/s, rad/s) at ``t0``.
        t0: its time (s); excitations are phased from t = 0.
        branch: "lower", "upper" or "given".
        kick: pinion velocity kick q1' (m/s) that reached the branch (0 for lower).
        motion: settled motion type per mesh before the reversal ("NI", "SSI", "DSI"),
            relative to the loaded flank; empty when not checked.
    """

    y0: jnp.ndarray
    t0: float = 0.0
    branch: str = eqx.field(static=True, default="given")
    kick: float = 0.0
    motion: tuple = eqx.field(static=True, default=())


def _grid_duration(duration: float, rate: float) -> tuple[int, float]:
    """(k, d): k intervals of 1/rate covering ``duration``; d makes simulate save k + 1
    samples whose last one is exactly at t0 + k / rate."""
    k = max(int(round(duration * rate)), 1)
    return k, (k + 0.5) / rate


def _settle(system, model, rpm, y0, settle, rate, rtol, atol, max_steps):
    k, d = _grid_duration(settle, rate)
    t0 = -(k / rate)
    return simulate(system, model, rpm, d, y0=y0, t0=t0, sample_rate_hz=rate,
                    rtol=rtol, atol=atol, max_steps=max_steps)


def _kicked(model, system, y, kick):
    """``y`` with the pinion's mesh-deflection rate q1' raised by ``kick`` (m/s): the first
    rate of a torsional state; a coupled train's modal rates that move mesh 1 alone (the
    least-norm ones: its other reported rows keep their rates)."""
    form = prepare(model, system)[1]
    if form.modal_k is None:
        return y.at[form.n].add(kick)
    rows = jnp.zeros(form.q.shape[0]).at[0].set(kick)
    return y.at[form.n:].add(jnp.linalg.lstsq(form.q, rows)[0])


def _need_3dof(model: GearTrainModel) -> None:
    if not model.grounded:
        raise ParameterError(
            f"model = {model.name!r}: transients need the general (3-DOF) model (make_model('3dof')), where"
            " a shaft to ground carries the load; the drive-mode model holds the output torque at its"
            " drive value")


def steady_start(system: Drivetrain | GearTrain, model: GearTrainModel, rpm: float, branch: str = "lower", *,
                 torque: float | None = None, ripple: float | None = None,
                 settle: float = DEFAULT_SETTLE_S, kicks=DEFAULT_KICKS, check_window: float = 0.05,
                 depth: float = GRAZING_DEPTH, rtol: float = 1e-8, atol: float = 1e-8,
                 max_steps: int = 4_000_000) -> SteadyStart:
    """Settle a steady motion at constant mean torque and return its state at t = 0.

    The run covers ``[-settle, 0]`` from :func:`flank_equilibrium` on the flank that
    carries ``torque``. ``branch = "lower"``: no kick (the no-impact motion where one
    exists; its motion type is reported, not enforced). ``branch = "upper"``: the
    kicks q1' (m/s) in ``kicks`` are tried in turn, and the first whose settled
    motion (last ``check_window`` s) has mesh 1 separating (SSI or DSI, relative to
    the loaded flank) is accepted: the impacting upper branch of Fig. 2.

    Args:
        system, model: drivetrain and the 3-DOF model.
        rpm: input speed Omega1 (rev/min).
        branch: "lower" or "upper".
        torque: mean torque (N m) of the steady motion; default ``system.motor.torque``.
        ripple: ripple ratio That, or None for the system's.
        settle: settling time (s).
        kicks: q1' kicks (m/s) tried for the upper branch, in order.
        check_window: final part of the settling run (s) whose motion type decides.
        depth: grazing depth (m) of :func:`jaxgear.motion_type`.

    Raises:
        ParameterError: bad arguments, or ``branch = "upper"`` and no kick reached an
            impacting motion (the speed may be outside the two-motion range).
        SolverError: a settling run failed.
    """
    _need_3dof(model)
    if branch not in ("lower", "upper"):
        raise ParameterError(f"branch = {branch!r}: choose 'lower' or 'upper'")
    check_speed("rpm", rpm)
    check_positive("settle", settle, "s")
    check_positive("check_window", check_window, "s")
    tq = float(np.asarray(system.motor.torque)) if torque is None else float(torque)
    s = as_train(steady_system(system, tq, ripple))   # converted once, here
    sign = 1.0 if tq > 0 else -1.0
    rate = default_sample_rate(s, float(rpm))
    y_eq = flank_equilibrium(model, s, rpm, t=-_grid_duration(settle, rate)[0] / rate)
    tried = (0.0,) if branch == "lower" else tuple(float(k) for k in kicks)
    if not tried:
        raise ParameterError("kicks = (): the upper-branch search needs at least one kick (m/s)")
    for kick in tried:
        h = _settle(s, model, rpm, _kicked(model, s, y_eq, sign * kick), settle, rate, rtol, atol, max_steps)
        mask = h.t >= h.t[-1] - check_window
        mt = motion_type(sign * h.relative, h.half_backlash, mask, depth)
        names = tuple(MOTION_NAMES[int(i)] for i in np.asarray(mt))
        if branch == "lower" or names[0] != "NI":
            y0 = h.final_state
            t_end = float(h.t[-1])          # 0 up to rounding of the sample grid
            return SteadyStart(y0=y0, t0=0.0 if abs(t_end) < 1e-12 else t_end, branch=branch,
                               kick=kick, motion=names)
    raise ParameterError(
        f"branch = 'upper' at rpm = {float(rpm)!r} rev/min: no impacting motion found; kicks q1' ="
        f" {', '.join(f'{k:g}' for k in tried)} m/s all settled to no impact on mesh 1 (the speed may"
        " lie outside the two-motion range, or the torque ripple is too small); pass y0 to start"
        " from a known state")
