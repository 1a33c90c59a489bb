"""Objectives over the steady-state response and their exact derivatives (design sensitivity).

An objective is a scalar function of a :class:`jaxgear.Drivetrain`, built on the
sweep engine's integrator (:mod:`jaxgear._sweep`: fixed-step RK4 in ``lax.scan``,
steps tied to the shaft angle, excitation precomputed per block), so ``jax.grad``
(reverse mode) and ``jax.jacfwd``/``jax.jvp`` (forward mode) pass through it.
For every speed of a grid, vmapped:

1. start from a given state and shaft angle (:class:`Starts`): the steady states a
   preliminary :func:`jaxgear.sweep_continuation` reached (the objective then follows
   that branch: up, down or both), or the static equilibrium; the starts are
   constants (no gradient flows into them);
2. settle ``windows.settle_revs`` revolutions (``start_revs`` from the equilibrium);
3. measure ``windows.measure_revs`` revolutions with Hann weights
   ``w_i = (2/N) sin^2(pi i / N)`` on the N step-end states: weighted mean and rms of
   q_j, and a log-sum-exp smooth maximum over time of ``|F_j| / Fbar_j``.

Objectives (:func:`make_objective`, kind):

* ``"rms"``: Hann-weighted rms of q_j at one speed (m);
* ``"band-rms"``: mean of that rms over the speeds (and branches) (m);
* ``"band-peak"``: smooth peak over the speeds, the power mean
  ``(mean_i rms_i^p)^(1/p)``, which is the log-sum-exp of ``log rms`` with
  temperature 1/p (m); between the band mean (p = 1) and the band max (p -> inf);
* ``"force-peak"``: peak dynamic mesh force ratio of mesh j, ``tau log sum_i w_i
  exp(|F_j|/(Fbar_j tau))`` over time (at most max |F_j|/Fbar_j, within about
  ``tau log(1/duty)`` of it), then the power mean over the speeds (-).

Why these choices make the derivatives right (measured: ``tests/test_sensitivity.py``
and ``benchmarks/gradient_cost.py``):

* Hann weights, not a rectangular window: the response holds the ripple and both
  mesh orders, which are not commensurate over a short window (tau_f = 20.5 rev at
  Ze = 12). A rectangular window's rms ripples with the window's phase, and its
  derivative in a frequency-like parameter (Ze, and through the natural
  frequencies every inertia and stiffness) picks up that ripple times the phase
  drift, which is large. The Hann window's leakage decays as 1/(cycles)^3.
* Phase reference for Ze: ``sin(Ze w1 t)`` at the absolute time of a continued run
  (hundreds of revolutions) has a derivative in Ze proportional to t. The start
  state belongs to the nominal Ze; the ripple phase is re-referenced so that the
  ripple's phase at the start angle theta0 stays that of the reference order
  ``starts.ze_ref``: ``gamma_k -> gamma_k + k (ze_ref - Ze) theta0``. The value is
  unchanged at the reference; the derivative is that of a steady state, not of a
  start with a suddenly shifted forcing.
* Settling: the derivative of a finite run differs from the steady-state
  derivative by the decaying transient of the sensitivity, ``~exp(-sigma t)`` (and
  ``t exp(-sigma t)`` for frequency shifts); :func:`gradient_windows` settles 6
  slowest decay times ``1 / (zeta w)`` from a continued steady state (e^-6 = 0.25%)
  and 12 from the equilibrium.
* Smoothing width and step (smooth backlash, the default for gradients): through a
  separation the discrete map must be smooth at the scale of one step, i.e. the
  smoothing layer must be crossed in a few steps, ``width >~ |q'| h``. At the
  paper's impacting motions (|q1'| ~ 0.15 m/s near fe = fn1) this needs width /
  step pairs such as 1 um with 32 steps per mesh period; see
  :data:`GRADIENT_WIDTH` and :data:`GRADIENT_STEPS_PER_CYCLE`, and the table that
  ``benchmarks/gradient_accuracy.py`` prints. Without separation the smoothed law equals
  the exact one to ``w exp(-d/w)`` (d = 10 um static deflection), i.e. exactly.
* Exact backlash: forward mode (``mode="forward"``) is well defined where no
  contact changes during the run (both meshes stay loaded: the law is linear
  there); :func:`exact_is_smooth` reports it from the run's minimum relative
  deflection. Across separations the exact law's damper switch makes the discrete
  map non-smooth and the derivative is not returned unless asked (``strict=False``).

Everything here is numerics: SI units, no files, plots or printing.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..analysis.design import check_names, get_param, set_params
from .._errors import ParameterError, SolverError, check_positive
from ..model.excitation import rpm_to_rad_s
from ..model.forcelaw import ExactBacklash
from ..model.equations import GearTrainModel, make_model, static_coordinates, static_equilibrium
from ..model.graph import as_train
from ..model.params import Drivetrain
from ..analysis.sweep import BLOCKS_PER_REV, Windows, _blocks, check_rpm_grid, choose_windows, sweep_continuation

def _apply(design, system, values):
    """``system`` with the named ``values``: :func:`set_params`, or ``design.apply``
    (e.g. :class:`jaxgear._design.ContactDesign`)."""
    return set_params(system, values) if design is None else design.apply(system, values)


def _names(design, names) -> list[str]:
    return check_names(names) if design is None else design.check(names)


def _get(design, system, name):
    return get_param(system, name) if design is None else design.get(system, name)


#: Default smoothing width (m) of the backlash law used for gradients.
GRADIENT_WIDTH = 1.0e-6
#: Default RK4 steps per period of the fastest fundamental excitation, for gradients.
GRADIENT_STEPS_PER_CYCLE = 32
#: Default temperature of the smooth maximum over time of |F|/Fbar (dimensionless).
FORCE_TEMPERATURE = 0.02
#: Default exponent p of the smooth peak over speeds (power mean).
PEAK_EXPONENT = 16.0

OBJECTIVES = ("rms", "band-rms", "band-peak", "force-peak")
#: Branch codes of :class:`Starts`.
BRANCHES = ("up", "down", "equilibrium")


def gradient_model(name: str = "nti", width: float = GRADIENT_WIDTH, **kwargs) -> GearTrainModel:
    """The smoothed-backlash model used for gradients: ``make_model(name, "smooth", width=width)``."""
    return make_model(name, "smooth", width=width, **kwargs)


def gradient_windows(system: Drivetrain, rpm, *, steps_per_cycle: int = GRADIENT_STEPS_PER_CYCLE,
                     settle_time_constants: float = 12.0, start_time_constants: float = 20.0,
                     measure_revs: float = 8.0, ze: float | None = None) -> Windows:
    """Windows for objectives: :func:`jaxgear.choose_windows` with gradient-grade defaults.

    Args:
        system: the nominal drivetrain (its Ze fixes the steps per revolution).
        rpm: the speed grid (rev/min).
        steps_per_cycle: RK4 steps per period of the fastest fundamental excitation.
        settle_time_constants: settle from a continued steady state, in slowest
            gear-mode decay times at the highest speed.
        start_time_constants: settle from the equilibrium, same unit.
        measure_revs: Hann-weighted measuring window (revolutions).
        ze: the largest ripple order the objective will see, if larger than the
            system's (keeps the steps per ripple period when Ze is a design variable).
    """
    if ze is not None:
        system = eqx.tree_at(lambda s: s.motor.ze, system, float(ze))
    return choose_windows(system, rpm, steps_per_cycle=steps_per_cycle,
                          settle_time_constants=settle_time_constants,
                          start_time_constants=start_time_constants, measure_revs=measure_revs)


# ---- where each run starts ---------------------------------------------------------
class Starts(eqx.Module):
    """Initial states of the runs of an objective, one per (branch, speed); constants.

    Attributes:
        rpm: speeds (rev/min), shape (S,).
        y0: states (SI), shape (S, 2 dof).
        theta0: input-shaft angles (rad), shape (S,).
        ze_ref: the ripple order the states belong to (phase reference).
        eq_ref: the static equilibrium of the system the states belong to, (2 dof,):
            a run starts from ``y0 + (equilibrium(system) - eq_ref)``, so the start
            follows the static equilibrium when a parameter moves it (backlash,
            static deflection, kt).
        branch: branch code of each entry, shape (S,): 0 up, 1 down, 2 equilibrium
            (:data:`BRANCHES`; an array, so objectives that differ only in it share
            one compilation).
        settled: True when the states are steady (settle ``settle_revs``), False
            from the equilibrium (settle ``start_revs``).
    """

    rpm: jnp.ndarray
    y0: jnp.ndarray
    theta0: jnp.ndarray
    ze_ref: jnp.ndarray
    eq_ref: jnp.ndarray
    branch: jnp.ndarray
    settled: bool = eqx.field(static=True)

    @property
    def size(self) -> int:
        return int(self.rpm.shape[0])

    @property
    def labels(self) -> list[str]:
        """Branch name of each entry."""
        return [BRANCHES[int(c)] for c in np.asarray(self.branch)]

    def select(self, index) -> "Starts":
        """The entries ``index`` (an int, slice or index array) as a new :class:`Starts`."""
        idx = np.atleast_1d(np.arange(self.size)[index])
        take = lambda a: jnp.asarray(a)[idx]  # noqa: E731
        return Starts(rpm=take(self.rpm), y0=take(self.y0), theta0=take(self.theta0),
                      ze_ref=self.ze_ref, eq_ref=self.eq_ref, branch=take(self.branch),
                      settled=self.settled)


def starts_from_equilibrium(system: Drivetrain, model: GearTrainModel, rpm) -> Starts:
    """Every speed from the static equilibrium at shaft angle 0 (the no-impact branch)."""
    rpm = check_rpm_grid(rpm)
    eq = np.asarray(static_equilibrium(model, system))
    y = np.broadcast_to(eq, (rpm.size, eq.shape[0]))
    return Starts(rpm=jnp.asarray(rpm), y0=jnp.asarray(y), theta0=jnp.zeros(rpm.size),
                  ze_ref=jnp.asarray(float(np.asarray(system.motor.ze))), eq_ref=jnp.asarray(eq),
                  branch=jnp.full(rpm.size, 2), settled=False)


def starts_from_sweep(system: Drivetrain, model: GearTrainModel, rpm, branch: str = "up", *,
                      windows: Windows | None = None, at=None, progress=None) -> Starts:
    """Steady states of a continuation sweep (up, down or both) of ``system``, ``model``.

    The objective then follows the chosen branch: "up" (from low speed, the lower
    branch in a two-motion range), "down" (the upper, impacting one), or "both"
    (the two lanes, S = 2 x speeds, up first).

    Args:
        rpm: the sweep's speed grid (rev/min).
        branch: "up", "down" or "both".
        windows: the sweep's windows (default :func:`jaxgear.choose_windows`).
        at: keep only these speeds of the grid (nearest grid points), e.g. one speed
            approached from above on the down branch; default all.
        progress: passed to :func:`jaxgear.sweep_continuation` (a progress callback).
    """
    rpm = np.sort(check_rpm_grid(rpm))
    if branch not in ("up", "down", "both"):
        raise ParameterError(f"branch = {branch!r}: choose up, down or both")
    res = sweep_continuation(system, model, rpm, direction=branch, windows=windows, progress=progress)
    labs = ["up", "down"] if branch == "both" else [branch]
    keep = np.arange(rpm.size) if at is None else np.unique(
        [int(np.argmin(np.abs(rpm - r))) for r in np.atleast_1d(np.asarray(at, float))])
    y = np.concatenate([res[b].state[keep] for b in labs])
    th = np.concatenate([res[b].theta[keep] for b in labs])
    return Starts(rpm=jnp.asarray(np.tile(rpm[keep], len(labs))), y0=jnp.asarray(y),
                  theta0=jnp.asarray(th), ze_ref=jnp.asarray(float(np.asarray(system.motor.ze))),
                  eq_ref=jnp.asarray(np.asarray(static_equilibrium(model, system))),
                  branch=jnp.asarray(np.repeat([BRANCHES.index(b) for b in labs], keep.size)),
                  settled=True)


# ---- the integrator with smooth accumulators ---------------------------------------
class Response(eqx.Module):
    """Smooth statistics of the measuring window, per start (SI units).

    Attributes:
        rms: Hann-weighted rms of (q1, q2[, xi]) about their weighted mean, (S, dof).
        mean: weighted mean of the same, (S, dof).
        force_peak: log-sum-exp smooth max over time of |F_j| / Fbar_j, (S, 2).
        max_force_ratio: the plain max of |F_j| / Fbar_j (no gradient), (S, 2).
        min_relative: min over the window of q_j - e_j (m) (no gradient), (S, 2):
            below b_j means the mesh left its drive flank.
        state, theta: final state and shaft angle, (S, 2 dof), (S,).
    """

    rms: jnp.ndarray
    mean: jnp.ndarray
    force_peak: jnp.ndarray
    max_force_ratio: jnp.ndarray
    min_relative: jnp.ndarray
    state: jnp.ndarray
    theta: jnp.ndarray


def _run(model, system, w1, theta, y, n_blocks, steps_per_rev, measure, temperature, checkpoint):
    """``n_blocks`` blocks of the sweep integrator (:func:`jaxgear._sweep._blocks`) from shaft
    angle ``theta``; with ``measure`` accumulate the Hann-weighted sums of q_j and q_j^2 and
    the streaming log-sum-exp of |F_j| / Fbar_j over the step ends.

    Returns (theta, y, accumulators or None, the reference q of the sums).
    """
    ref = jax.lax.stop_gradient(static_coordinates(model, system))
    n, m_count = ref.shape[0], len(as_train(system).meshes)
    if not measure:
        theta, y, _ = _blocks(model, system, w1, theta, y, n_blocks, steps_per_rev,
                              checkpoint=checkpoint, packed=False)
        return theta, y, None, ref
    block = steps_per_rev // BLOCKS_PER_REV
    n_total = n_blocks * block
    fbar = as_train(system).mean_mesh_forces()

    def accumulate(acc, kb, zs, ms, taus):
        i = kb * block + jnp.arange(1, block + 1, dtype=float)
        w = (2.0 / n_total) * jnp.sin(jnp.pi * i / n_total) ** 2               # Hann, sums to 1
        dq = zs - ref
        ratio = jnp.abs(ms.force) / fbar
        s1, s2, m, lse, fmax, rmin = acc
        m_new = jax.lax.stop_gradient(jnp.maximum(m, ratio.max(0)))
        lse = lse * jnp.exp((m - m_new) / temperature) + (w[:, None] * jnp.exp(
            (ratio - m_new) / temperature)).sum(0)
        return (s1 + (w[:, None] * dq).sum(0), s2 + (w[:, None] * dq * dq).sum(0), m_new, lse,
                jnp.maximum(fmax, jax.lax.stop_gradient(ratio).max(0)),
                jnp.minimum(rmin, jax.lax.stop_gradient(ms.relative).min(0)))

    z = jnp.zeros(n, y.dtype)
    acc0 = (z, z, jnp.zeros(m_count), jnp.zeros(m_count), jnp.zeros(m_count), jnp.full(m_count, jnp.inf))
    theta, y, acc = _blocks(model, system, w1, theta, y, n_blocks, steps_per_rev, accumulate, acc0,
                            checkpoint=checkpoint, packed=False)
    return theta, y, acc, ref


def _phase_referenced(system, ze_ref, theta_ref):
    """Ripple phases shifted so that the ripple phase at theta_ref is that of ``ze_ref``."""
    k = jnp.arange(1, system.motor.ripple_phase.shape[0] + 1, dtype=float)
    gamma = system.motor.ripple_phase + k * (ze_ref - system.motor.ze) * theta_ref
    return eqx.tree_at(lambda s: s.motor.ripple_phase, system, gamma)


def steady_response(system: Drivetrain, model: GearTrainModel, starts: Starts, windows: Windows, *,
                    temperature: float = FORCE_TEMPERATURE, checkpoint: bool = False) -> Response:
    """Settle and measure every start (vmapped); differentiable in ``system``.

    Args:
        system: the drivetrain (any leaf may be a tracer).
        model: the model (:func:`gradient_model` for gradients).
        starts: where the runs start (:class:`Starts`), treated as constants.
        windows: steps and windows (:func:`gradient_windows`); static.
        temperature: of the smooth max over time of |F|/Fbar.
        checkpoint: rematerialise each block in reverse mode (memory O(blocks)).

    Returns:
        :class:`Response`.
    """
    y0 = jax.lax.stop_gradient(starts.y0) + (static_equilibrium(model, system)
                                              - jax.lax.stop_gradient(starts.eq_ref))
    th0 = jax.lax.stop_gradient(starts.theta0)
    w1s = rpm_to_rad_s(starts.rpm)
    settle = windows.settle_blocks if starts.settled else windows.start_blocks
    spr = windows.steps_per_rev

    centre = 2 * jnp.pi * (settle + windows.measure_blocks / 2) / BLOCKS_PER_REV

    def one(w1, y, theta):
        s = _phase_referenced(system, starts.ze_ref, theta + centre)
        theta, y, _, _ = _run(model, s, w1, theta, y, settle, spr, False, temperature, checkpoint)
        theta, y, acc, ref = _run(model, s, w1, theta, y, windows.measure_blocks, spr, True,
                                  temperature, checkpoint)
        s1, s2, m, lse, fmax, rmin = acc
        var = jnp.maximum(s2 - s1 ** 2, 1e-60)
        return (jnp.sqrt(var), s1 + ref, m + temperature * jnp.log(lse), fmax, rmin, y, theta)

    rms, mean, fpk, fmax, rmin, y, th = jax.vmap(one)(w1s, y0, th0)
    return Response(rms=rms, mean=mean, force_peak=fpk, max_force_ratio=fmax, min_relative=rmin,
                    state=y, theta=th)


def power_mean(x, p):
    """Smooth maximum ``(mean x^p)^(1/p)`` of positive values = exp(LSE(p log x) / p) / S^(1/p)."""
    lx = jnp.log(x)
    return jnp.exp((jax.scipy.special.logsumexp(p * lx) - jnp.log(x.size)) / p)


# ---- objectives --------------------------------------------------------------------
class Objective(eqx.Module):
    """A scalar objective of the steady response; call it on a :class:`Drivetrain`.

    Build with :func:`make_objective`. ``objective(system)`` returns the value
    (m for the rms kinds, dimensionless for ``force-peak``); it is a pure JAX
    function of ``system``'s leaves.

    Attributes:
        kind: one of :data:`OBJECTIVES`.
        model: the model integrated.
        starts: initial states (constants).
        windows: steps and windows (static).
        index: coordinate (0: q1, 1: q2[, 2: xi]) or mesh (0, 1) for force-peak.
        exponent: p of the smooth peak over speeds.
        temperature: of the smooth max over time (force-peak).
        checkpoint: rematerialise blocks in reverse mode.
    """

    kind: str = eqx.field(static=True)
    model: GearTrainModel
    starts: Starts
    windows: Windows = eqx.field(static=True)
    index: int = eqx.field(static=True, default=0)
    exponent: float = eqx.field(static=True, default=PEAK_EXPONENT)
    temperature: float = eqx.field(static=True, default=FORCE_TEMPERATURE)
    checkpoint: bool = eqx.field(static=True, default=False)

    @property
    def unit(self) -> str:
        return "-" if self.kind == "force-peak" else ("rad" if self.index == 2 else "m")

    def response(self, system: Drivetrain) -> Response:
        return steady_response(system, self.model, self.starts, self.windows,
                               temperature=self.temperature, checkpoint=self.checkpoint)

    def reduce(self, r: Response):
        """The objective's value from a :class:`Response`."""
        if self.kind == "force-peak":
            x = r.force_peak[:, self.index]
            return x[0] if x.shape[0] == 1 else power_mean(x, self.exponent)
        x = r.rms[:, self.index]
        if self.kind == "rms":
            return x[0]
        if self.kind == "band-rms":
            return jnp.mean(x)
        return power_mean(x, self.exponent)

    def __call__(self, system: Drivetrain):
        return self.reduce(self.response(system))


def make_objective(kind: str, system: Drivetrain, model: GearTrainModel | None = None, rpm=None, *,
                   coordinate: int = 0, branch: str = "up", at=None, starts: Starts | None = None,
                   windows: Windows | None = None, sweep_windows: Windows | None = None,
                   exponent: float = PEAK_EXPONENT, temperature: float = FORCE_TEMPERATURE,
                   checkpoint: bool = False, progress=None) -> Objective:
    """Build an objective over the steady response of ``system``.

    Args:
        kind: "rms" (one speed), "band-rms", "band-peak" or "force-peak".
        system: the nominal drivetrain: it sets the windows and the start states.
        model: default :func:`gradient_model` ("nti", smooth backlash, 1 um).
        rpm: speed or speed grid (rev/min); "rms" needs exactly one speed.
        coordinate: q_j index (0, 1; 2 for xi in 3-DOF) or mesh index for force-peak.
        branch: "up", "down", "both" (continuation sweeps of the nominal system over
            ``rpm``) or "equilibrium" (every speed from the static equilibrium).
        at: evaluate only at these speeds of the sweep grid ``rpm`` (e.g. "rms" at one
            speed of the down branch: ``rpm=np.arange(7200, 6499, -100), at=6500``).
        starts: give the starts directly instead (overrides rpm and branch).
        windows: default :func:`gradient_windows`.
        sweep_windows: windows of the continuation sweep that makes the starts
            (default :func:`jaxgear.choose_windows` of ``system``). Fix them (with
            ``measure_revs``, and the steps from the largest Ze) when objectives are
            rebuilt in a loop over a varying Ze, so that nothing recompiles.
        exponent: p of the smooth peak over speeds ("band-peak", "force-peak").
        temperature: of the smooth max over time ("force-peak").
        checkpoint: rematerialise blocks in reverse mode.
        progress: progress callback of the continuation sweep that makes the starts.

    Raises:
        ParameterError: unknown kind, empty or bad speed range, bad coordinate.
    """
    if kind not in OBJECTIVES:
        raise ParameterError(f"objective = {kind!r} is unknown (known: {', '.join(OBJECTIVES)})")
    model = gradient_model() if model is None else model
    if starts is None:
        if rpm is None:
            raise ParameterError("rpm: give the speed or speed grid (rev/min) of the objective")
        rpm = check_rpm_grid(rpm)
    else:
        rpm = np.unique(np.asarray(starts.rpm))
    n_idx = (len(as_train(system).meshes) if kind == "force-peak"
             else len(as_train(system).coordinate_names(model.grounded)))
    if not (isinstance(coordinate, (int, np.integer)) and 0 <= coordinate < n_idx):
        what = "mesh" if kind == "force-peak" else "coordinate"
        raise ParameterError(f"{what} = {coordinate!r}: choose 0..{n_idx - 1}")
    check_positive("exponent", exponent)
    check_positive("temperature", temperature)
    windows = windows or gradient_windows(system, rpm)
    if starts is None:
        if branch == "equilibrium":
            starts = starts_from_equilibrium(system, model, rpm if at is None else at)
        else:
            starts = starts_from_sweep(system, model, rpm, branch, at=at, progress=progress,
                                       windows=sweep_windows or choose_windows(system, rpm))
    if kind == "rms" and starts.size != 1:
        raise ParameterError(f"objective = 'rms' is at one speed and branch; got {starts.size} runs"
                             " (use band-rms for a band)")
    return Objective(kind=kind, model=model, starts=starts, windows=windows, index=int(coordinate),
                     exponent=float(exponent), temperature=float(temperature), checkpoint=checkpoint)


# ---- derivatives -------------------------------------------------------------------
@eqx.filter_jit
def _value(objective, system):
    return objective(system)


@eqx.filter_jit
def _value_and_grad_reverse(objective, system, p0, design=None):
    return jax.value_and_grad(lambda p: objective(_apply(design, system, p)))(p0)


@eqx.filter_jit
def _value_and_grad_forward(objective, system, p0, design=None):
    def f(p):
        v = objective(_apply(design, system, p))
        return v, v
    g, v = jax.jacfwd(f, has_aux=True)(p0)
    return v, g


@eqx.filter_jit
def _values_batch(objective, system, batch, design=None):
    return jax.vmap(lambda p: objective(_apply(design, system, p)))(batch)


@eqx.filter_jit
def _response(objective, system):
    return objective.response(system)


def response(objective: Objective, system: Drivetrain) -> Response:
    """The :class:`Response` (per-start statistics) of ``objective``'s runs at ``system`` (jitted)."""
    return _response(objective, system)


def _check_finite(what: str, value, gradient=None):
    """Raise :class:`SolverError` when a value or a derivative came out non-finite."""
    if not np.isfinite(value):
        raise SolverError(f"{what}: the objective is {value} (the integration became non-finite;"
                          " a smaller step, steps_per_cycle, may help)")
    bad = [n for n, g in (gradient or {}).items() if not np.isfinite(g)]
    if bad:
        raise SolverError(f"{what}: the derivative with respect to {', '.join(bad)} is non-finite")


def evaluate(objective: Objective, system: Drivetrain) -> float:
    """The objective's value at ``system`` (compiled once per objective structure).

    Raises:
        SolverError: the value is not finite.
    """
    v = float(_value(objective, system))
    _check_finite(objective.kind, v)
    return v


def value_and_gradient(objective: Objective, system: Drivetrain, names, *, mode: str = "reverse",
                       strict: bool = True, design=None):
    """Objective value and its derivatives with respect to the named parameters.

    Args:
        objective: from :func:`make_objective`.
        system: where to differentiate.
        names: parameter names (:data:`jaxgear._design.PARAMETERS`), a list or a
            comma string.
        mode: "reverse" (``jax.value_and_grad``: one backward pass for any number of
            parameters) or "forward" (``jax.jacfwd``: one tangent per parameter).
        strict: with the exact backlash law, refuse (ParameterError) unless the run
            keeps both meshes in contact (see :func:`exact_is_smooth`).
        design: how named values become a system: None for :func:`set_params` (the
            Table names), or a :class:`jaxgear._design.ContactDesign` (excitations from
            the tooth contact model, with the modifications as parameters).

    Returns:
        (value, {name: dJ/dp}) as floats, SI units.

    Raises:
        ParameterError: unknown names or modes; the exact law across a separation.
        SolverError: the value or a derivative is not finite.
    """
    names = _names(design, names)
    if mode not in ("reverse", "forward"):
        raise ParameterError(f"mode = {mode!r}: choose reverse or forward")
    if strict and isinstance(objective.model.backlash, ExactBacklash):
        ok, why = exact_is_smooth(objective, system)
        if not ok:
            raise ParameterError("the exact backlash law is not differentiable here: " + why
                                 + "; use the smoothed law (gradient_model) or strict=False")
    if "kt" in names and not objective.model.grounded:
        raise ParameterError("kt: the driveline stiffness enters the 3-DOF model only"
                             " (make_model('3dof', ...)); in the 2-DOF models dJ/dkt = 0")
    p0 = {n: _get(design, system, n) for n in names}
    fn = _value_and_grad_reverse if mode == "reverse" else _value_and_grad_forward
    v, g = fn(objective, system, p0, design)
    v, g = float(v), {n: float(g[n]) for n in names}
    _check_finite(objective.kind, v, g)
    return v, g


def exact_is_smooth(objective: Objective, system: Drivetrain, margin: float = 0.0):
    """Whether every run of ``objective`` stays on the drive flanks of both meshes.

    There the exact dead-zone law is linear (``g = x - b``, ``h = 1``) and the
    objective is as smooth as the excitations, so forward (or reverse) mode gives
    its derivative. Checked on the measuring window's minimum of ``q_j - e_j``
    against ``b_j + margin`` (m). Returns (ok, reason).
    """
    r = _response(objective, system)
    gap = np.asarray(r.min_relative) - np.asarray(system.half_backlash)[None, :] - margin
    if np.all(gap > 0):
        return True, "no separation"
    bad = np.argwhere(gap <= 0)
    i, j = bad[0]
    return False, (f"mesh {j + 1} separates at {float(objective.starts.rpm[i]):g} rpm"
                   f" ({bad.shape[0]} run/mesh pairs)")


#: Default central-difference steps: relative to |p| unless listed here (absolute).
FD_ABSOLUTE = {"ze": 1e-4, "ripple_phase": 1e-4, "crown": 1e-4}
#: Absolute central-difference step (m) of the contact model's modifications, at rel_step 1e-4.
#: 0.01 nm: with the tangent split a slice entering contact bends the response sharply (the
#: slope of Weber's line contact vanishes only as 1/ln(1/f)), and a 1 nm step straddles such
#: bends (measured: 50-70% off on train B at 6000-7000 rpm, 7e-5 with 0.01 nm).
FD_MODIFICATION_M = 1e-11


def finite_difference_steps(system: Drivetrain, names, rel_step: float = 1e-4, *, design=None) -> dict:
    """Central-difference step per parameter: ``rel_step |p|`` or :data:`FD_ABSOLUTE`.

    The ripple ratio uses ``rel_step max(|That|, 0.01)``; the contact model's
    modifications (:class:`jaxgear._design.ContactDesign`) an absolute
    :data:`FD_MODIFICATION_M` (they may be 0).
    """
    from ..analysis.design import is_modification

    out = {}
    for n in _names(design, names):
        if n in FD_ABSOLUTE:
            out[n] = FD_ABSOLUTE[n] * rel_step / 1e-4
        elif is_modification(n):
            out[n] = FD_MODIFICATION_M * rel_step / 1e-4
        else:
            v = abs(float(np.asarray(get_param(system, n))))
            out[n] = rel_step * (max(v, 0.01) if n == "ripple" else v)
            if out[n] == 0.0:
                raise ParameterError(f"{n} = 0: give an absolute finite-difference step")
    return out


def check_finite_difference_steps(system, names, steps: dict | None = None, *, rel_step: float = 1e-4,
                                  design=None):
    """The steps and base values of :func:`finite_differences` for ``names``, checked before
    any run: a modification of the contact model must exceed its step (it cannot go
    negative). Returns (steps, values), each {name: float} (SI).

    Raises:
        ParameterError: naming the modification, its value and its step (m).
    """
    from ..analysis.design import is_modification

    names = _names(design, names)
    steps = steps or finite_difference_steps(system, names, rel_step, design=design)
    p0 = {n: float(np.asarray(_get(design, system, n))) for n in names}
    for n in names:
        if is_modification(n) and p0[n] <= steps[n]:
            raise ParameterError(f"{n} = {p0[n]:g} m: a central difference needs the modification"
                                 f" above its step {steps[n]:g} m (it cannot go negative)")
    return steps, p0


def _central_differences(batched, objective, system, names, steps, rel_step, design):
    """``(f(p + h e_n) - f(p - h e_n)) / 2h`` per name, all 2 n designs in one ``batched`` call.

    A modification of the contact model must exceed its step (it cannot go negative).
    """
    names = _names(design, names)
    steps, p0 = check_finite_difference_steps(system, names, steps, rel_step=rel_step, design=design)
    rows = [{m: p0[m] + (sgn * steps[n] if m == n else 0.0) for m in names}
            for n in names for sgn in (1.0, -1.0)]
    batch = {m: jnp.asarray([r[m] for r in rows]) for m in names}
    vals = np.asarray(batched(objective, system, batch, design))
    return {n: (vals[2 * i] - vals[2 * i + 1]) / (2 * steps[n]) for i, n in enumerate(names)}


def finite_differences(objective: Objective, system: Drivetrain, names, steps: dict | None = None,
                       *, rel_step: float = 1e-4, design=None) -> dict:
    """Central differences ``(J(p + h) - J(p - h)) / 2h`` per named parameter.

    All 2 n perturbed systems run in one vmapped call. ``design`` as in
    :func:`value_and_gradient`. Returns {name: dJ/dp}.
    """
    fd = _central_differences(_values_batch, objective, system, names, steps, rel_step, design)
    return {n: float(v) for n, v in fd.items()}


@eqx.filter_jit
def _rms_batch(objective, system, batch, design=None):
    return jax.vmap(lambda p: objective.response(_apply(design, system, p)).rms[:, objective.index])(batch)


def profile_finite_differences(objective: Objective, system: Drivetrain, names, steps: dict | None = None,
                               *, rel_step: float = 1e-4, design=None) -> dict:
    """Central differences of the rms of q_j at every start of ``objective`` (the profile of
    :func:`sensitivity_profile`). Returns {name: d rms / dp, shape (S,)}."""
    return _central_differences(_rms_batch, objective, system, names, steps, rel_step, design)


def elasticities(value: float, gradient: dict, system: Drivetrain, *, design=None) -> dict:
    """``d ln J / d ln p = (p / J) dJ/dp`` per parameter (0 where p = 0)."""
    return {n: float(np.asarray(_get(design, system, n))) * g / value for n, g in gradient.items()}


def sensitivity_profile(system: Drivetrain, model: GearTrainModel, rpm, names, *,
                        coordinate: int = 0, branch: str = "up", windows: Windows | None = None,
                        mode: str = "forward"):
    """rms of q_j at every speed and its derivatives, one objective per speed.

    The Fig. 2 curve's sensitivity along the speed axis: a vector-valued objective
    (the S rms values) differentiated by forward mode (one tangent per parameter:
    cheap for a few parameters and many speeds).

    Returns (rms (S,), {name: d rms / dp (S,)}, the :class:`Objective` whose
    ``response`` gives the rms; pass it to :func:`profile_finite_differences`).
    """
    names = check_names(names)
    rpm = check_rpm_grid(rpm)
    windows = windows or gradient_windows(system, rpm)
    if branch == "equilibrium":
        starts = starts_from_equilibrium(system, model, rpm)
    else:
        starts = starts_from_sweep(system, model, rpm, branch, windows=choose_windows(system, rpm))
    obj = Objective(kind="band-rms", model=model, starts=starts, windows=windows,
                    index=int(coordinate))
    p0 = {n: get_param(system, n) for n in names}
    rms, jac = _profile(obj, system, p0, mode)
    return np.asarray(rms), {n: np.asarray(jac[n]) for n in names}, obj


@eqx.filter_jit
def _profile(obj, system, p0, mode):
    def f(p):
        r = obj.response(set_params(system, p)).rms[:, obj.index]
        return r, r
    jac = jax.jacfwd(f, has_aux=True) if mode == "forward" else jax.jacrev(f, has_aux=True)
    g, v = jac(p0)
    return v, g



# ---- checks of a profile (added for the notebooks; nothing above depends on them) ---------
def separation(objective: Objective, system: Drivetrain) -> np.ndarray:
    """Whether mesh j leaves its drive flank in run i of ``objective``: the measuring window's
    minimum of ``q_j - e_j`` is below ``b_j`` (m). NumPy bool, shape (S, meshes)."""
    r = _response(objective, system)
    return np.asarray(r.min_relative) < np.asarray(system.half_backlash)[None, :]


def check_profile(objective: Objective, system: Drivetrain, names, gradient: dict, *, at=None,
                  rel_step: float = 1e-4, threshold: float = 1e-3) -> dict:
    """Automatic derivatives of a :func:`sensitivity_profile` against central differences.

    Args:
        objective, gradient: the objective and {name: d rms / dp (S,)} that
            :func:`sensitivity_profile` returned.
        names: the parameters to check.
        at: speeds (rev/min) to check, every branch at each; default every run.
        rel_step: the finite-difference step (:func:`finite_difference_steps`).
        threshold: derivatives whose scaled size ``|dJ/dp| u / J`` (u = |p|, or 1 for
            ze, ripple_phase, crown and p = 0) is below it are not compared (NaN).

    Returns:
        dict of NumPy arrays over the checked runs: ``rpm`` (rev/min), ``branch`` (names),
        ``separates`` (mesh 1 leaves its drive flank), ``relative_difference``
        {name: |AD - FD| / |FD|} and ``worst`` (the largest, float).
    """
    names = check_names(names)
    idx = np.arange(objective.starts.size)
    if at is not None:
        want = np.atleast_1d(np.asarray(at, float))
        idx = idx[np.isin(np.asarray(objective.starts.rpm), want)]
        if idx.size == 0:
            raise ParameterError(f"at = {want.tolist()!r} rev/min: none of these speeds is in the profile")
    sub = Objective(kind=objective.kind, model=objective.model, starts=objective.starts.select(idx),
                    windows=objective.windows, index=objective.index, exponent=objective.exponent,
                    temperature=objective.temperature, checkpoint=objective.checkpoint)
    fd = profile_finite_differences(sub, system, names, rel_step=rel_step)
    rms = np.asarray(_response(sub, system).rms)[:, objective.index]
    rel = {}
    for n in names:
        p = abs(float(np.asarray(get_param(system, n))))
        u = 1.0 if (p == 0 or n in ("ze", "ripple_phase", "crown")) else p
        ad, f = np.asarray(gradient[n])[idx], np.asarray(fd[n])
        significant = np.abs(f) * u / rms > threshold
        rel[n] = np.where(significant, np.abs(ad - f) / np.where(significant, np.abs(f), 1.0), np.nan)
    worst = max([float(np.nanmax(r)) for r in rel.values() if np.any(np.isfinite(r))], default=0.0)
    return {"rpm": np.asarray(sub.starts.rpm, float), "branch": sub.starts.labels,
            "separates": separation(sub, system)[:, 0], "relative_difference": rel, "worst": worst}

__all__ = [
    "GRADIENT_WIDTH", "GRADIENT_STEPS_PER_CYCLE", "FORCE_TEMPERATURE", "PEAK_EXPONENT", "OBJECTIVES",
    "gradient_model", "gradient_windows", "Starts", "starts_from_equilibrium", "starts_from_sweep",
    "Response", "steady_response", "power_mean", "Objective", "make_objective", "evaluate", "response",
    "value_and_gradient", "exact_is_smooth", "finite_difference_steps", "finite_differences",
    "elasticities", "sensitivity_profile", "profile_finite_differences", "BRANCHES", "separation",
    "check_profile",
]

