"""Drive-regen transients with vibro-impacts (paper Sec. 4, Eq. 10), on the 3-DOF model.

A coupled train (:mod:`jaxgear.model.coupled`) runs the same transients in its general
model, where its driveline spring (``[load] driveline_stiffness``) holds the load body to
the vehicle (docs/coupled.md); its histories then carry the bearings' forces too.

A *scenario* is a schedule of mean motor torques: ``torques[0]`` until ``times[0]``,
then ``torques[1]`` (reached linearly over ``ramp`` seconds, a step when ``ramp = 0``,
Eq. 10), and for a drive-regen-drive sequence ``torques[2]`` after ``times[1]``. Each
reversal is expressed through the :class:`jaxgear.Motor` fields ``torque``,
``regen_torque``, ``t_star`` and ``ramp``; a sequence with two reversals runs as two
chained :func:`jaxgear.simulate` calls, the second starting from the final state of
the first (see :func:`run_transient` for how the state is carried across).

A run starts from a steady motion at the chosen speed (:func:`steady_start`): by
default the one reached from the static equilibrium on the loaded flank (the
no-impact, lower branch where there is one), or the impacting, upper branch found
by kicking the pinion, or any state ``y0`` a caller supplies (for example from a
sweep). The damping is that of the system given; the paper's Sec. 4 uses the
transient set (alpha = 10 1/s, beta = 28e-7 s) for the whole run, and so do the
defaults here: the motion before t* is then the steady motion of the same system.

Metrics (:func:`transient_metrics`) count contact events with a hysteresis rule
(:func:`contact_states`): a mesh is *in contact* with a flank once it is deeper than
``depth`` (default :data:`jaxgear.analysis.metrics.GRAZING_DEPTH` = 5 nm) beyond the
boundary, *in the backlash* once it is more than ``depth`` inside it, and otherwise
keeps its previous state. An impact is an entry into contact from the backlash, so
a grazing wiggle of a few nanometres about a boundary never counts.

The offsets ``e_j = q_sj - L_j / k_j`` of Eqs. (6)-(7) use the load ``L_j`` at which
the mesh series were computed (:attr:`jaxgear.MeshExcitation.load`), not the running
motor torque, so every segment of a schedule sees the same e_j on both flanks
(docs/model.md 4) and the carried state needs no shift for the paper's presets;
:func:`_carry_state` still keeps q_j - e_j continuous for meshes built without a load.

This module holds the runs (:func:`run_transient`, :func:`scan_reversal_phase`); the
pieces live in modules of their own and are imported back here: the schedules in
:mod:`jaxgear.analysis.scenarios`, the starting states in
:mod:`jaxgear.analysis.transient_start`, the result in :mod:`jaxgear.analysis.transient_result`,
the signal tools in :mod:`jaxgear.analysis.signals` and the metrics in
:mod:`jaxgear.analysis.transient_metrics`.

Everything here is numerics: no files, plots or printing. Units are SI.
"""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, SolverError, check_positive, check_speed
from ..model.equations import GearTrainModel, prepare
from ..model.graph import GearTrain, as_train
from ..model.linear_form import linear_form
from ..model.params import Drivetrain, validate
from .scenarios import (Scenario, _with_schedule, drive_regen_drive, reversal,  # noqa: F401
                        segment_system, steady_system, with_ripple)
from .signals import contact_states, dominant_frequency, flank_switches, impact_times, spectrogram  # noqa: F401
from .simulate import TimeHistory, default_sample_rate, simulate
from .transient_metrics import JSON_KEYS, reversal_metrics, transient_metrics  # noqa: F401
from .transient_result import TransientResult, driveline_column  # noqa: F401
from .transient_start import (DEFAULT_KICKS, DEFAULT_SETTLE_S, SteadyStart, _grid_duration,  # noqa: F401
                              _need_3dof, _settle, excitation_offset, flank_equilibrium, steady_start)


# ---- runs ----------------------------------------------------------------------------
def _carry_state(model, old, new, t, y, rpm):
    """State for ``new`` at time t that keeps q_j - e_j and its rate from ``old``.

    The offsets e_j of Eq. (6)-(7) are built from the motor's mean torque, so two
    systems that differ in ``motor.torque`` place the backlash at different q; the
    physical contact state (q - e, q' - e') must be continuous across the junction.
    """
    e0, r0 = excitation_offset(model, old, t, rpm)
    e1, r1 = excitation_offset(model, new, t, rpm)
    _, form = prepare(model, new)
    pad = jnp.zeros(form.shaft_k.shape[0])
    dz = jnp.concatenate([e1 - e0, pad, r1 - r0, pad]).reshape(2, -1)
    dx = dz if form.identity_q else jnp.linalg.lstsq(form.q, dz.T)[0].T
    return y + dx.reshape(-1)


def _concat(histories, mean_force):
    t = np.concatenate([histories[0].t] + [h.t[1:] for h in histories[1:]])

    def cat(name):
        parts = [getattr(histories[0], name)] + [getattr(h, name)[1:] for h in histories[1:]]
        return np.concatenate(parts)

    return TimeHistory(t=t, q=cat("q"), qd=cat("qd"), force=cat("force"), relative=cat("relative"),
                       half_backlash=histories[0].half_backlash, mean_force=mean_force,
                       rpm=histories[0].rpm, num_steps=sum(h.num_steps for h in histories),
                       shaft_torque=cat("shaft_torque"), names=histories[0].names,
                       final_state=histories[-1].final_state)


def run_transient(system: Drivetrain | GearTrain, model: GearTrainModel, rpm: float, scenario: Scenario,
                  duration: float, *, start="lower", settle: float = DEFAULT_SETTLE_S,
                  kicks=DEFAULT_KICKS, sample_rate_hz: float | None = None, rtol: float = 1e-8,
                  atol: float = 1e-8, max_steps: int = 10_000_000) -> TransientResult:
    """Simulate a drive-regen scenario (Eq. 10) from a steady state, on the 3-DOF model (Eq. 5).

    Args:
        system: the drivetrain; its damping is used throughout (the paper's Sec. 4
            uses ``paper_train(..., damping="transient")``). The motor's
            torque/regen_torque/t_star/ramp are replaced by the scenario's. A coupled
            train with a driveline (:attr:`jaxgear.CoupledTrain.driveline_stiffness`) runs
            its general model; :func:`jaxgear.analysis.coupled_history.transient_bearing_loads`
            reads its bearings' forces.
        model: the 3-DOF model, ``make_model("3dof")``.
        rpm: input speed Omega1 (rev/min), constant.
        scenario: the torque schedule (:func:`reversal`, :func:`drive_regen_drive`).
        duration: recorded time (s) from the start state's t0 (0 for a settled start);
            the reversal times are absolute and must fall inside the record.
        start: "lower" or "upper" (found by :func:`steady_start` at the first torque),
            a :class:`SteadyStart`, or a state array y0 (taken at t = 0).
        settle, kicks: passed to :func:`steady_start`.
        sample_rate_hz: saved samples per second (default 64 per mesh-1 period).
        rtol, atol, max_steps: solver settings of :func:`jaxgear.simulate`.

    Two reversals run as two chained :func:`jaxgear.simulate` calls, the second from
    the last saved state of the first (a sample at or just before the second t*);
    the mesh offsets e_j depend on ``motor.torque`` in the model, so the state is
    shifted to keep q_j - e_j and its rate continuous (:func:`_carry_state`).

    Returns:
        :class:`TransientResult`.

    Raises:
        ParameterError: bad arguments (2-DOF model, reversal outside the record, ...).
        SolverError: an integration failed (raise ``max_steps`` if it ran out).
    """
    _need_3dof(model)
    if not as_train(system).has_ground_shaft():     # no load path: raises, naming what to give
        linear_form(as_train(system), True)
    check_speed("rpm", rpm)
    check_positive("duration", duration, "s")
    if not isinstance(scenario, Scenario):
        raise ParameterError(f"scenario = {scenario!r}: build one with reversal() or drive_regen_drive()")
    for i in range(len(scenario.times)):       # each reversal within the tables' torque band
        validate(segment_system(system, scenario, i))
    system = as_train(system)                  # converted once, here, for every run below
    first = steady_system(system, scenario.torques[0], scenario.ripple)
    if isinstance(start, str):
        start = steady_start(first, model, rpm, start, settle=settle, kicks=kicks, rtol=rtol,
                             atol=atol, max_steps=max_steps)
    elif not isinstance(start, SteadyStart):
        y0 = jnp.asarray(start, float)
        n = prepare(model, system)[1].n
        if y0.shape != (2 * n,) or not np.all(np.isfinite(np.asarray(y0))):
            raise ParameterError(f"start = {np.asarray(y0)}: a state y0 must be {2 * n} finite numbers"
                                 " (coordinates, then rates) in SI units")
        start = SteadyStart(y0=y0, t0=0.0, branch="given")
    t0 = float(start.t0)
    t_end = t0 + float(duration)
    for i, ts in enumerate(scenario.times):
        if not t0 < float(ts) < t_end:
            raise ParameterError(f"scenario.times[{i}] = {float(ts)!r} s: the reversal must fall inside"
                                 f" the record ({t0:g} s, {t_end:g} s); lengthen duration")
    rate = default_sample_rate(system, float(rpm)) if sample_rate_hz is None else float(sample_rate_hz)
    check_positive("sample_rate_hz", rate, "Hz")
    kw = dict(sample_rate_hz=rate, rtol=rtol, atol=atol, max_steps=max_steps)
    # segment boundaries: on the sample grid, at or just before each later reversal
    cuts = [t0] + [t0 + math.floor((float(ts) - t0) * rate) / rate for ts in scenario.times[1:]]
    cuts.append(t_end)
    histories, y = [], start.y0
    prev = None
    for i in range(len(scenario.times)):
        seg = segment_system(system, scenario, i)
        if prev is not None:
            y = _carry_state(model, prev, seg, cuts[i], y, rpm)
        span = cuts[i + 1] - cuts[i]
        if i < len(scenario.times) - 1:
            _, span = _grid_duration(span, rate)
        try:
            h = simulate(seg, model, rpm, span, y0=y, t0=cuts[i], **kw)
        except SolverError as err:
            raise SolverError(f"transient segment {i + 1} ({cuts[i]:g} s to {cuts[i + 1]:g} s): {err}") from err
        histories.append(h)
        y = h.final_state
        prev = seg
    hist = _concat(histories, np.asarray(first.mean_mesh_forces(), float))
    tmax = max(abs(float(t)) for t in scenario.torques)
    ref = np.abs(np.asarray(system.mean_mesh_forces(tmax), float))
    return TransientResult(history=hist, scenario=scenario, start=start, reference_force=ref,
                           driveline=system.load_shaft)


def scan_reversal_phase(system: Drivetrain | GearTrain, model: GearTrainModel, rpm: float, torques, t_star: float,
                        duration: float, *, start, phases: int = 8, ramp: float = 0.0,
                        stop_at_lower: bool = True, progress=None,
                        **kwargs) -> list[tuple[float, TransientResult, dict]]:
    """Reversals at t* = ``t_star`` + k/``phases`` of a ripple period, k = 0..phases-1.

    In a two-motion speed range the regen-side branch that a reversal reaches depends
    on the instant t* (at 6800 rpm, That = 0.3 about half of the instants land on the
    lower branch; t* shifts of 0.2 us can change it: the transient is chaotic). This
    runs the instants in order, stopping after the first whose final motion is no
    impact on both meshes when ``stop_at_lower``.

    Args:
        torques: (drive, regen) mean torques (N m).
        t_star: first reversal instant (s).
        start: as in :func:`run_transient` (a :class:`SteadyStart` saves re-settling).
        phases: instants per ripple period (a mesh-1 period when the ripple is 0).
        progress: optional callback ``progress(done, total)`` after each instant.
        kwargs: passed to :func:`run_transient`.

    Returns:
        [(t*, :class:`TransientResult`, :func:`transient_metrics` dict), ...].
    """
    if int(phases) < 1:
        raise ParameterError(f"phases = {phases!r}: need at least 1")
    s = system if kwargs.get("ripple") is None else with_ripple(system, kwargs.pop("ripple"))
    s = as_train(s)                            # converted once, here, for every instant
    ripple = float(np.max(np.asarray(s.motor.effective_ripple))) if np.size(s.motor.ripple) else 0.0
    order = float(np.asarray(s.motor.ze)) if ripple > 0 else s.mesh_orders[0]
    period = 60.0 / (float(rpm) * order)
    out = []
    for k in range(int(phases)):
        ts = float(t_star) + k * period / int(phases)
        res = run_transient(s, model, rpm, reversal(torques[0], torques[1], ts, ramp=ramp), duration,
                            start=start, **kwargs)
        m = transient_metrics(res)
        out.append((ts, res, m))
        if progress is not None:
            progress(k + 1, int(phases))
        if stop_at_lower and m["motion_after"] == ["NI", "NI"]:
            break
    return out


__all__ = [
    "Scenario", "reversal", "drive_regen_drive", "SteadyStart", "steady_start", "flank_equilibrium",
    "TransientResult", "run_transient", "scan_reversal_phase", "contact_states", "impact_times", "dominant_frequency",
    "spectrogram", "flank_switches", "reversal_metrics", "transient_metrics", "DEFAULT_KICKS", "JSON_KEYS",
    "driveline_column",
]
