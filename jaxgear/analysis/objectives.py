"""Objectives over the steady-state response: smooth, differentiable scalars of a train.

An objective is a scalar function of a :class:`jaxgear.Drivetrain` (or any
:class:`jaxgear.GearTrain`), built on the
sweep engine's integrator (:mod:`jaxgear.analysis.integrator`: fixed-step RK4 in ``lax.scan``,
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

Where the runs start is :mod:`jaxgear.analysis.objective_starts`; the derivatives of an
objective are :mod:`jaxgear.analysis.derivatives`, its profile along the speed axis
:mod:`jaxgear.analysis.profiles`. Everything here is numerics: SI units, no files, plots
or printing.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, check_positive
from ..model.equations import GearTrainModel, Prepared, make_model, prepare, static_coordinates_of, static_equilibrium
from ..model.excitation import rpm_to_rad_s
from ..model.coupled.train import CoupledTrain
from ..model.graph import GearTrain, as_train
from ..model.params import Drivetrain
from .integrator import _blocks
from .objective_starts import Starts, starts_from_equilibrium, starts_from_sweep
from .windows import BLOCKS_PER_REV, Windows, check_rpm_grid, choose_windows

#: Default smoothing width (m) of the backlash law used for gradients.
GRADIENT_WIDTH = 1.0e-6
#: Default RK4 steps per period of the fastest fundamental excitation, for gradients.
GRADIENT_STEPS_PER_CYCLE = 32
#: Default temperature of the smooth maximum over time of |F|/Fbar (dimensionless).
FORCE_TEMPERATURE = 0.02
#: Default exponent p of the smooth peak over speeds (power mean).
PEAK_EXPONENT = 16.0

OBJECTIVES = ("rms", "band-rms", "band-peak", "force-peak")


def gradient_model(name: str = "nti", width: float = GRADIENT_WIDTH, **kwargs) -> GearTrainModel:
    """The smoothed-backlash model used for gradients: ``make_model(name, "smooth", width=width)``."""
    return make_model(name, "smooth", width=width, **kwargs)


def gradient_windows(system: Drivetrain | GearTrain, rpm, *, steps_per_cycle: int = GRADIENT_STEPS_PER_CYCLE,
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
    """``n_blocks`` blocks of the sweep integrator (:func:`jaxgear.analysis.integrator._blocks`) from shaft
    angle ``theta``; with ``measure`` accumulate the Hann-weighted sums of q_j and q_j^2 and
    the streaming log-sum-exp of |F_j| / Fbar_j over the step ends.

    Returns (theta, y, accumulators or None, the reference q of the sums).
    """
    prepared = prepare(model, system)             # the train and its form, built once here
    ref = jax.lax.stop_gradient(static_coordinates_of(model, *prepared))
    n, m_count = ref.shape[0], len(prepared.train.meshes)
    if not measure:
        theta, y, _ = _blocks(model, prepared, w1, theta, y, n_blocks, steps_per_rev,
                              checkpoint=checkpoint, packed=False)
        return theta, y, None, ref
    block = steps_per_rev // BLOCKS_PER_REV
    n_total = n_blocks * block
    fbar = prepared.train.mean_mesh_forces()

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
    theta, y, acc = _blocks(model, prepared, w1, theta, y, n_blocks, steps_per_rev, accumulate, acc0,
                            checkpoint=checkpoint, packed=False)
    return theta, y, acc, ref


def _phase_referenced(system, ze_ref, theta_ref):
    """Ripple phases shifted so that the ripple phase at theta_ref is that of ``ze_ref``."""
    k = jnp.arange(1, system.motor.ripple_phase.shape[0] + 1, dtype=float)
    gamma = system.motor.ripple_phase + k * (ze_ref - system.motor.ze) * theta_ref
    return eqx.tree_at(lambda s: s.motor.ripple_phase, system, gamma)


def steady_response(system: Drivetrain | GearTrain, model: GearTrainModel, starts: Starts, windows: Windows, *,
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
    prepared = prepare(model, system)        # the train and its form, once for every run
    y0 = jax.lax.stop_gradient(starts.y0) + (static_equilibrium(model, prepared)
                                              - jax.lax.stop_gradient(starts.eq_ref))
    th0 = jax.lax.stop_gradient(starts.theta0)
    w1s = rpm_to_rad_s(starts.rpm)
    settle = windows.settle_blocks if starts.settled else windows.start_blocks
    spr = windows.steps_per_rev

    centre = 2 * jnp.pi * (settle + windows.measure_blocks / 2) / BLOCKS_PER_REV

    def one(w1, y, theta):
        # the ripple phase does not enter the form: each run's train with the one form
        s = Prepared(_phase_referenced(prepared.train, starts.ze_ref, theta + centre), prepared.form)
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
        row_unit: the unit of the rms kinds' row where it is not a torsional coordinate's
            (a coupled train: "m" for a mesh's deflection, "rad" for the driveline, "N" for
            a bearing's force); None for a torsional train.
    """

    kind: str = eqx.field(static=True)
    model: GearTrainModel
    starts: Starts
    windows: Windows = eqx.field(static=True)
    index: int = eqx.field(static=True, default=0)
    exponent: float = eqx.field(static=True, default=PEAK_EXPONENT)
    temperature: float = eqx.field(static=True, default=FORCE_TEMPERATURE)
    checkpoint: bool = eqx.field(static=True, default=False)
    row_unit: str | None = eqx.field(static=True, default=None)

    @property
    def unit(self) -> str:
        if self.kind == "force-peak":
            return "-"
        if self.row_unit is not None:
            return self.row_unit
        return "rad" if self.index == 2 else "m"

    def response(self, system: Drivetrain | GearTrain) -> Response:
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

    def __call__(self, system: Drivetrain | GearTrain):
        return self.reduce(self.response(system))


def make_objective(kind: str, system: Drivetrain | GearTrain, model: GearTrainModel | None = None, rpm=None, *,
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
        coordinate: q_j index (0, 1; 2 for xi in 3-DOF) or mesh index for force-peak; for
            a coupled train, the index of a reported row
            (:meth:`jaxgear.CoupledTrain.coordinate_names`: the meshes' deflections, then
            each bearing's force in x, y, z) or of a mesh for force-peak.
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
    system = as_train(system)                      # converted once, here, for every run below
    model = gradient_model() if model is None else model
    if starts is None:
        if rpm is None:
            raise ParameterError("rpm: give the speed or speed grid (rev/min) of the objective")
        rpm = check_rpm_grid(rpm)
    else:
        rpm = np.unique(np.asarray(starts.rpm))
    n_idx = (len(system.meshes) if kind == "force-peak"
             else len(system.coordinate_names(model.grounded)))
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
    row_unit = None
    if isinstance(system, CoupledTrain):           # meshes (m), the driveline (rad), bearings (N)
        name = system.coordinate_names(model.grounded)[int(coordinate)]
        row_unit = "N" if name.startswith("bearing.") else ("rad" if name == "driveline" else "m")
    return Objective(kind=kind, model=model, starts=starts, windows=windows, index=int(coordinate),
                     exponent=float(exponent), temperature=float(temperature), checkpoint=checkpoint,
                     row_unit=row_unit)
