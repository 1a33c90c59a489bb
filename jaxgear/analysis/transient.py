"""Drive-regen transients with vibro-impacts (paper Sec. 4, Eq. 10), on the 3-DOF model.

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
``depth`` (default :data:`jaxgear._metrics.GRAZING_DEPTH` = 5 nm) beyond the
boundary, *in the backlash* once it is more than ``depth`` inside it, and otherwise
keeps its previous state. An impact is an entry into contact from the backlash, so
a grazing wiggle of a few nanometres about a boundary never counts.

The offsets ``e_j = q_sj - L_j / k_j`` of Eqs. (6)-(7) use the load ``L_j`` at which
the mesh series were computed (:attr:`jaxgear.MeshExcitation.load`), not the running
motor torque, so every segment of a schedule sees the same e_j on both flanks
(docs/model.md 4) and the carried state needs no shift for the paper's presets;
:func:`_carry_state` still keeps q_j - e_j continuous for meshes built without a load.

Everything here is numerics: no files, plots or printing. Units are SI.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, SolverError, check_finite, check_positive, check_speed
from ..model.excitation import rpm_to_rad_s
from ..analysis.metrics import GRAZING_DEPTH, MOTION_NAMES, motion_type
from ..model.equations import GearTrainModel, excitation, prepare
from ..model.graph import as_train
from ..model.linear_form import static_forces
from ..model.params import Drivetrain
from ..analysis.simulate import TimeHistory, default_sample_rate, simulate

#: Pinion velocity kicks q1' (m/s) tried in turn by :func:`steady_start` to reach the
#: impacting (upper) branch. At 6800 rpm, That = 0.3 (train A, 200 N m, 3-DOF) the
#: first that works is 0.3 m/s with the transient damping and 3 m/s with the steady
#: damping (whose basin is smaller; 1.5 m/s works for some phases of the kick).
DEFAULT_KICKS = (0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 5.0)

#: Default settling time (s) before the recorded history: four time constants of
#: the gear modes with the transient damping (zeta ~ 1.4% at 1.48 kHz: 0.08 s).
DEFAULT_SETTLE_S = 0.3


# ---- scenarios --------------------------------------------------------------------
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


def with_ripple(system: Drivetrain, ripple: float | None) -> Drivetrain:
    """``system`` with a single-harmonic ripple ratio That (phase kept), or unchanged if None."""
    if ripple is None:
        return system
    phase = jnp.atleast_1d(system.motor.ripple_phase)[:1]
    return eqx.tree_at(lambda s: (s.motor.ripple, s.motor.ripple_phase), system,
                       (jnp.array([float(ripple)]), phase))


def segment_system(system: Drivetrain, scenario: Scenario, index: int) -> Drivetrain:
    """The system whose :class:`Motor` runs reversal ``index`` of ``scenario`` (Eq. 10).

    ``torque = torques[index]``, ``regen_torque = torques[index + 1]``,
    ``t_star = times[index]``, ``ramp = scenario.ramp``; the ripple set by the scenario.
    """
    return _with_schedule(with_ripple(system, scenario.ripple), scenario.torques[index],
                          scenario.torques[index + 1], scenario.times[index], scenario.ramp)


def steady_system(system: Drivetrain, torque: float, ripple: float | None = None) -> Drivetrain:
    """``system`` at constant mean torque ``torque`` (N m): no reversal (t* = inf)."""
    return _with_schedule(with_ripple(system, ripple), torque, torque, float("inf"), 0.0)


def _with_schedule(system, torque, regen_torque, t_star, ramp):
    # 0-d arrays, not Python floats: jit then traces them, and runs that differ only
    # in the schedule share one compilation
    vals = tuple(jnp.asarray(float(v), float) for v in (torque, regen_torque, t_star, ramp))
    return eqx.tree_at(
        lambda s: (s.motor.torque, s.motor.regen_torque, s.motor.t_star, s.motor.ramp), system, vals)


# ---- steady starting states ---------------------------------------------------------
def excitation_offset(model: GearTrainModel, system, t, rpm):
    """(o_j(t), o_j'(t)) of every mesh (m, m/s): the offsets ``e_j + eps_j`` of Eqs. (4),
    (6)-(7), so that ``(Q x)_j - o_j = q_j - e_j`` is the argument of the backlash law."""
    w1 = rpm_to_rad_s(jnp.asarray(rpm, float))
    exc = excitation(model, as_train(system), jnp.asarray(t, float), w1)
    return exc.offset, exc.offset_rate


def flank_equilibrium(model: GearTrainModel, system, rpm: float, t: float = 0.0):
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


def _need_3dof(model: GearTrainModel) -> None:
    if not model.grounded:
        raise ParameterError(
            f"model = {model.name!r}: transients need the general (3-DOF) model (make_model('3dof')), where"
            " a shaft to ground carries the load; the drive-mode model holds the output torque at its"
            " drive value")


def steady_start(system: Drivetrain, model: GearTrainModel, rpm: float, branch: str = "lower", *,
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
    s = steady_system(system, tq, ripple)
    sign = 1.0 if tq > 0 else -1.0
    rate = default_sample_rate(s, float(rpm))
    y_eq = flank_equilibrium(model, s, rpm, t=-_grid_duration(settle, rate)[0] / rate)
    tried = (0.0,) if branch == "lower" else tuple(float(k) for k in kicks)
    if not tried:
        raise ParameterError("kicks = (): the upper-branch search needs at least one kick (m/s)")
    for kick in tried:
        h = _settle(s, model, rpm, y_eq.at[y_eq.shape[0] // 2].add(sign * kick), settle, rate, rtol, atol, max_steps)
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


# ---- runs ----------------------------------------------------------------------------
class TransientResult(eqx.Module):
    """A transient run: the history, the schedule and where it started.

    Attributes:
        history: the :class:`jaxgear.TimeHistory` over ``[start.t0, start.t0 + duration]``;
            ``mean_force`` holds the static mesh forces of the first torque (N).
        scenario: the :class:`Scenario`.
        start: the :class:`SteadyStart`.
        reference_force: |Fbar_j| (N) at the larger of the scheduled |torques|, the
            steady mesh force that the peak-force ratios compare with, shape (2,).
        driveline: name of the shaft whose twist is the driveline coordinate xi: the
            load shaft (:attr:`jaxgear.model.graph.GearTrain.load_shaft`, the shaft
            that carries the load to ground; "driveline" on the paper's train), or None.
    """

    history: TimeHistory
    scenario: Scenario
    start: SteadyStart
    reference_force: np.ndarray
    driveline: str | None = eqx.field(static=True, default=None)

    @property
    def driveline_index(self) -> int | None:
        """Column of :attr:`driveline` in ``history.q`` (meshes, then shafts), or None."""
        return driveline_column(self.history, self.driveline)


def driveline_column(history: TimeHistory, driveline: str | None = None) -> int | None:
    """Column of the driveline twist xi in ``history.q``: the shaft named ``driveline``
    (the load shaft), or the first shaft when ``driveline`` is None; None for a history
    without shafts (the drive-mode model)."""
    n_mesh = np.shape(history.half_backlash)[0]
    if np.shape(history.q)[1] <= n_mesh:
        return None
    names = tuple(history.names)
    if driveline is not None and driveline in names[n_mesh:]:
        return n_mesh + names[n_mesh:].index(driveline)
    return n_mesh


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


def run_transient(system: Drivetrain, model: GearTrainModel, rpm: float, scenario: Scenario,
                  duration: float, *, start="lower", settle: float = DEFAULT_SETTLE_S,
                  kicks=DEFAULT_KICKS, sample_rate_hz: float | None = None, rtol: float = 1e-8,
                  atol: float = 1e-8, max_steps: int = 10_000_000) -> TransientResult:
    """Simulate a drive-regen scenario (Eq. 10) from a steady state, on the 3-DOF model (Eq. 5).

    Args:
        system: the drivetrain; its damping is used throughout (the paper's Sec. 4
            uses ``paper_train(..., damping="transient")``). The motor's
            torque/regen_torque/t_star/ramp are replaced by the scenario's.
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
    check_speed("rpm", rpm)
    check_positive("duration", duration, "s")
    if not isinstance(scenario, Scenario):
        raise ParameterError(f"scenario = {scenario!r}: build one with reversal() or drive_regen_drive()")
    from ..model.params import validate

    for i in range(len(scenario.times)):       # each reversal within the tables' torque band
        validate(segment_system(system, scenario, i))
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
                           driveline=as_train(system).load_shaft)


def scan_reversal_phase(system: Drivetrain, model: GearTrainModel, rpm: float, torques, t_star: float,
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


# ---- metrics -------------------------------------------------------------------------
def contact_states(relative, half_backlash, depth: float = GRAZING_DEPTH) -> np.ndarray:
    """Contact state per sample and mesh with hysteresis: +1 drive, 0 backlash, -1 coast.

    A sample is +1 if ``q - e > b + depth``, -1 if ``q - e < -b - depth``, 0 if
    ``|q - e| < b - depth``; inside the +-depth bands about a boundary it keeps the
    previous state (leading band samples count as touching that flank). Excursions that stay
    within ``depth`` of a boundary therefore never change the state.

    Args:
        relative: q_j - e_j (m), shape (N, 2) (or (N,)).
        half_backlash: b_j (m), shape (2,) (or scalar).
        depth: hysteresis half-width (m), >= 0.
    """
    x = np.asarray(relative, float)
    b = np.asarray(half_backlash, float)
    if depth < 0 or not math.isfinite(depth):
        raise ParameterError(f"depth = {depth!r} m: must be finite and non-negative")
    one = x.ndim == 1
    if one:
        x = x[:, None]
        b = np.atleast_1d(b)
    st = np.full(x.shape, 2, dtype=np.int8)   # 2: undetermined (inside a band)
    st[x > b + depth] = 1
    st[x < -b - depth] = -1
    st[np.abs(x) < b - depth] = 0
    nearest = np.where(x > 0, 1, -1).astype(np.int8)   # a band sample touches that flank
    out = np.empty_like(st)
    for j in range(x.shape[1]):
        col = st[:, j]
        known = col != 2
        idx = np.where(known, np.arange(col.size), 0)
        np.maximum.accumulate(idx, out=idx)
        filled = col[idx]
        before_first = ~np.maximum.accumulate(known)
        filled[before_first] = nearest[before_first, j]
        out[:, j] = filled
    return out[:, 0] if one else out


def impact_times(states, t, flank: int | None = None) -> np.ndarray:
    """Times (s) of the entries into contact (impacts) in a state sequence of
    :func:`contact_states` for one mesh: state 0 followed by +-1 (or ``flank`` only).
    Returns the time of the first sample in contact."""
    s = np.asarray(states)
    t = np.asarray(t)
    prev, cur = s[:-1], s[1:]
    hit = (cur != 0) & (cur != prev)
    if flank is not None:
        hit &= cur == flank
    return t[1:][hit]


def flank_switches(states, flank: int) -> int:
    """Number of times a state sequence of :func:`contact_states` (one mesh) arrives on
    ``flank`` having last touched the other flank: the visits to ``flank``, however
    many impacts (rattle) each visit holds. After the first arrival on the new flank
    these are the double-sided impact cycles."""
    s = np.asarray(states)
    touched = s[s != 0]
    if touched.size < 2:
        return 0
    return int(np.sum((touched[1:] == flank) & (touched[:-1] == -flank)))


def dominant_frequency(x, dt: float, *, pad: int = 8) -> float:
    """Frequency (Hz) of the largest peak of the Hann-windowed amplitude spectrum of x
    (mean and linear trend removed, zero-padded ``pad`` times, parabolic peak
    interpolation); NaN when that peak lies below two cycles of the record (f < 2 / T):
    no oscillation is resolved there (an overdamped decay after the reversal put its
    peak at 0.96 Hz in a 0.4 s record, whose resolution is 2.5 Hz)."""
    x = np.asarray(x, float)
    if x.size < 8:
        return float("nan")
    n = np.arange(x.size)
    x = x - np.polyval(np.polyfit(n, x, 1), n)
    nfft = int(2 ** math.ceil(math.log2(x.size * pad)))
    amp = np.abs(np.fft.rfft(x * np.hanning(x.size), nfft))
    k = int(np.argmax(amp[1:])) + 1
    if 1 <= k < amp.size - 1:
        a, b_, c = np.log(amp[k - 1:k + 2] + 1e-300)
        den = a - 2 * b_ + c
        k = k + (0.5 * (a - c) / den if den != 0 else 0.0)
    f = float(k / (nfft * dt))
    return f if f >= 2.0 / (x.size * dt) else float("nan")


def spectrogram(x, dt: float, *, window_s: float, overlap: float = 0.75):
    """Short-time amplitude spectrum of x (Hann windows of ``window_s`` s).

    Returns (times s: window centres, frequencies Hz, amplitudes (n_freq, n_time) in
    the unit of x, a pure sine of amplitude A showing a peak close to A).
    """
    x = np.asarray(x, float)
    check_positive("window_s", window_s, "s")
    if not 0 <= overlap < 1:
        raise ParameterError(f"overlap = {overlap!r}: must be in [0, 1)")
    n = max(int(round(window_s / dt)), 8)
    if x.size < n:
        raise ParameterError(f"window_s = {window_s!r} s is longer than the signal ({x.size * dt:g} s)")
    hop = max(int(n * (1 - overlap)), 1)
    starts = np.arange(0, x.size - n + 1, hop)
    w = np.hanning(n)
    frames = np.stack([x[s:s + n] - x[s:s + n].mean() for s in starts]) * w
    amp = np.abs(np.fft.rfft(frames, axis=1)).T * 2.0 / w.sum()
    return (starts + n / 2) * dt, np.fft.rfftfreq(n, dt), amp


def reversal_metrics(history: TimeHistory, t_star: float, t_end: float, old_sign: int, new_sign: int,
                     reference_force, *, depth: float = GRAZING_DEPTH,
                     window: float | None = None, driveline: str | None = None) -> dict:
    """Metrics of one reversal from flank ``old_sign`` to ``new_sign`` (+1 drive, -1 coast).

    Over ``[t_star, t_end)`` per mesh j:

    - ``impacts``: entries into contact with either flank (:func:`impact_times`);
    - ``drive_side_returns``: double-sided impact cycles, the returns to the old
      flank (the drive flank for drive-to-regen) after the first arrival on the new
      one, each counted once however many impacts the visit holds
      (:func:`flank_switches`);
    - ``peak_force_ratio``: max |F_j| / ``reference_force[j]``;
    - ``settle_time_s``: time from t* to the last sample off the new flank, or None
      if the mesh is still off it during the final ``window`` s (not settled, or an
      impacting steady motion);
    - ``arrival_time_s``: time from t* to the first contact with the new flank, or None;
    - ``motion_before`` / ``motion_after``: :func:`jaxgear.motion_type` ("NI", "SSI",
      "DSI") relative to the old flank over the ``window`` s before t*, and relative
      to the new flank over the final ``window`` s;

    and ``xi_dominant_hz``: :func:`dominant_frequency` of xi over ``[t_star, t_end)``
    (Hz; the driveline mode fd, 45 Hz in the paper, when it dominates), None for a
    2-DOF history or where no oscillation is resolved (under two cycles after t*).

    Args:
        window: seconds (default a quarter of ``t_end - t_star``).
        driveline: name of the shaft whose twist is xi (the load shaft,
            :attr:`TransientResult.driveline`); None: the first shaft.
    """
    t = np.asarray(history.t)
    rel = np.asarray(history.relative)
    b = np.asarray(history.half_backlash)
    force = np.asarray(history.force)
    ref = np.asarray(reference_force, float)
    if window is None:
        window = 0.25 * (t_end - t_star)
    check_positive("window", window, "s")
    after = (t >= t_star) & (t < t_end)
    if not np.any(after):
        raise ParameterError(f"t_star = {t_star!r} s: no samples after it in the history")
    last = t[after][-1]
    final = after & (t >= last - window)
    before = (t < t_star) & (t >= t_star - window)
    states = contact_states(rel, b, depth)
    out = {k: [] for k in ("peak_force_ratio", "impacts", "drive_side_returns", "settle_time_s",
                           "arrival_time_s", "motion_before", "motion_after")}
    for j in range(rel.shape[1]):
        # include the last sample before t* so that a contact change at t* is seen
        i0 = max(int(np.argmax(after)) - 1, 0)
        sl = slice(i0, int(np.nonzero(after)[0][-1]) + 1)
        sj, tj = states[sl, j], t[sl]
        hits = impact_times(sj, tj)
        hits = hits[hits >= t_star]
        arrivals = impact_times(sj, tj, flank=new_sign)
        arrivals = arrivals[arrivals >= t_star]
        if arrivals.size:
            first = arrivals[0]
            returns = flank_switches(sj[tj >= first], old_sign)
            arrival = float(first - t_star)
        else:
            returns, arrival = 0, None
        off = after & (states[:, j] != new_sign)
        if np.any(off & final):
            settle = None
        elif np.any(off):
            settle = float(t[off][-1] - t_star)
        else:
            settle = 0.0
        out["impacts"].append(int(hits.size))
        out["drive_side_returns"].append(returns)
        out["settle_time_s"].append(settle)
        out["arrival_time_s"].append(arrival)
        out["peak_force_ratio"].append(float(np.max(np.abs(force[after, j])) / ref[j]))
    mb = motion_type(jnp.asarray(old_sign * rel), jnp.asarray(b), jnp.asarray(before), depth) \
        if np.any(before) else None
    ma = motion_type(jnp.asarray(new_sign * rel), jnp.asarray(b), jnp.asarray(final), depth)
    out["motion_before"] = [MOTION_NAMES[int(i)] for i in np.asarray(mb)] if mb is not None else [None] * rel.shape[1]
    out["motion_after"] = [MOTION_NAMES[int(i)] for i in np.asarray(ma)]
    q = np.asarray(history.q)
    col = driveline_column(history, driveline)
    if col is not None:            # the load shaft's twist (the paper's driveline xi)
        f = dominant_frequency(q[after, col], float(t[1] - t[0]))
        out["xi_dominant_hz"] = f if np.isfinite(f) else None     # None: none resolved
    else:
        out["xi_dominant_hz"] = None
    return out


def transient_metrics(result: TransientResult, *, depth: float = GRAZING_DEPTH,
                      window: float | None = None) -> dict:
    """Metrics of a :class:`TransientResult` (see :func:`reversal_metrics`).

    Returns the first reversal's metrics at the top level, and when the scenario has
    two reversals also ``"reversals"``: the list of both, each over the time up to
    the next reversal (or the end of the record).
    """
    h = result.history
    t_end = float(h.t[-1] + (h.t[1] - h.t[0]))   # the window includes the last sample
    per = [reversal_metrics(h, ts, te, so, sn, result.reference_force, depth=depth, window=window,
                            driveline=result.driveline)
           for ts, te, so, sn in result.scenario.phases(t_end)]
    out = dict(per[0])
    if len(per) > 1:
        out["reversals"] = per
    return out


JSON_KEYS = ("peak_force_ratio", "impacts", "drive_side_returns", "settle_time_s", "xi_dominant_hz",
             "motion_before", "motion_after")

__all__ = [
    "Scenario", "reversal", "drive_regen_drive", "SteadyStart", "steady_start", "flank_equilibrium",
    "TransientResult", "run_transient", "scan_reversal_phase", "contact_states", "impact_times", "dominant_frequency",
    "spectrogram", "flank_switches", "reversal_metrics", "transient_metrics", "DEFAULT_KICKS", "JSON_KEYS",
    "driveline_column",
]
