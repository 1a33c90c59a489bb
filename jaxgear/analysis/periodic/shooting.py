"""Periodic orbits by multiple shooting on the sweep's RK4 map, and their Floquet multipliers.

The fundamental period tau_f (:mod:`jaxgear.analysis.periodic.problem`) is cut into ``segments``
equal pieces; the unknowns are the states at the segment starts, ``u = (y_0, ..., y_{M-1})``
(scaled: deflections per 1 um, rates per 1e-2 m/s), and the residual is

    r_i = Phi_i(y_i) - y_{i+1},   i = 0 .. M-1,   y_M = y_0,

with Phi_i the fixed-step RK4 map over segment i (:func:`jaxgear.analysis.sweep.rk4_steps`,
the integrator of every sweep, ``steps`` RK4 steps per period). Cutting the period keeps
Newton well conditioned when an unstable orbit grows by many orders of magnitude over
tau_f (20.5 revolutions on the paper's train). Each segment's Jacobian ``J_i = dPhi_i/dy_i``
and its parameter derivative come from forward-mode derivatives of the integrator (one
``jacfwd`` over the 2 n + 1 tangents per segment, all segments at once under ``vmap``), and
the monodromy matrix is their product ``M = J_{M-1} ... J_0``; its eigenvalues are the
Floquet multipliers.

Kinks of the exact backlash law (docs/model.md 10): plain RK4 steps make the step map jump
wherever a stage crosses a contact boundary (the contact damper switches on there), which
breaks a branch into pieces. With the exact law the steps are event located
(:func:`rk4_located_steps`): a step that changes a contact is split at the located crossing,
so the map is continuous, smooth away from grazing, and ``jacfwd`` gives its exact
derivative; Newton converges quadratically (``tests/test_orbits_full_te.py``). The smoothed law
uses plain steps. The sweeps keep plain RK4; orbits and sweeps agree within the RK4 error (and
with adaptive diffrax to about 2e-4 at 16 steps per cycle, falling 16x at 32: fourth order).

Stiff modes: the steps are raised by the sweeps' rule where the highest natural frequency
would take more than 2.5 rad per step at the lowest speed (``rpm_min``,
:func:`steps_per_revolution`).
"""

from __future__ import annotations

import dataclasses
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ...model.coupled.train import CoupledTrain
from ..._errors import ParameterError, check_speed
from ...model.equations import ExactBacklash, GearTrainModel, coordinates, dynamics, excitation, mesh_forces, prepare
from ...model.graph import as_train
from ...model.linear_form import apply_q, reported_rows, with_spin
from ..sweep import BLOCKS_PER_REV, choose_windows, rk4_steps
from .problem import AbstractPeriodicProblem, as_arrays, check_parameter, check_value, period_revolutions

LENGTH_SCALE = 1e-6      # m per unit of the scaled deflection unknowns
RATE_SCALE = 1e-2        # m/s per unit of the scaled rate unknowns


class Shooting(AbstractPeriodicProblem):
    """Multiple shooting over the fundamental period (see the module doc).

    Attributes (besides the interface's):
        segments: number of shooting segments M.
        steps: RK4 steps per period (a multiple of ``segments``).
        located: end steps at contact changes (exact backlash; :func:`rk4_located_steps`).
        steps_per_cycle, rpm_min: the rule ``steps`` came from (:func:`default_steps`);
            problems derived from this one (the ripple-only problem of
            :func:`jaxgear.analysis.periodic.response.middle_orbit`) use the same.
    """

    segments: int = eqx.field(static=True)
    steps: int = eqx.field(static=True)
    located: bool = eqx.field(static=True, default=False)
    steps_per_cycle: int = eqx.field(static=True, default=16)
    rpm_min: float | None = eqx.field(static=True, default=None)

    @property
    def size(self) -> int:
        return self.segments * 2 * self.n

    def _scale(self):
        n = self.n
        return jnp.concatenate([jnp.full(n, LENGTH_SCALE), jnp.full(n, RATE_SCALE)])

    def _states(self, u):
        return u.reshape(self.segments, 2 * self.n) * self._scale()

    def _segment(self, system, w1, period, i, y):
        """Phi_i(y): RK4 over segment i (start time i period / M); (step-end states, step-end excitations)."""
        model = self.model
        train, form = prepare(model, system)
        form = with_spin(form, w1)               # a coupled train's gyroscopic term at this speed
        per = self.steps // self.segments
        h = period / self.steps
        if self.located:
            loads = train.excitation_loads()
            ex_at = lambda t: excitation(model, train, t, w1, loads)
            t0 = i * per * h
            ys = rk4_located_steps(model, form, ex_at, y, t0, h, per)
            return ys, jax.vmap(ex_at)(t0 + (jnp.arange(per) + 1.0) * h)
        ts = (i * per + jnp.arange(2 * per + 1) / 2.0) * h
        ex = jax.vmap(lambda t: excitation(model, train, t, w1))(ts)
        ys, stages = rk4_steps(model, form, ex, y, h)
        return ys, stages[2]

    def _maps(self, u, lam):
        system, w1, period = self.at(lam)
        ys = self._states(u)
        idx = jnp.arange(self.segments, dtype=float)
        ends = jax.vmap(lambda i, y: self._segment(system, w1, period, i, y)[0][-1])(idx, ys)
        return ys, ends

    def residual(self, u, lam):
        ys, ends = self._maps(u, lam)
        return ((ends - jnp.roll(ys, -1, axis=0)) / self._scale()).ravel()

    def linearise(self, u, lam):
        """(F, dF/du, dF/dlam) from per-segment forward-mode Jacobians (2 n + 1 tangents each)."""
        m, d = self.segments, 2 * self.n
        scale = self._scale()
        ys = self._states(u)
        idx = jnp.arange(m, dtype=float)

        def seg(i, y, lam):
            system, w1, period = self.at(lam)
            return self._segment(system, w1, period, i, y)[0][-1]

        def seg_jac(i, y):
            # one forward pass with the 2 n + 1 tangents (state and parameter) and the primal
            def f(yl):
                end = seg(i, yl[:d], yl[d])
                return end, end

            jac, end = jax.jacfwd(f, has_aux=True)(jnp.concatenate([y, jnp.reshape(lam, (1,)).astype(y.dtype)]))
            return end, jac[:, :d], jac[:, d]

        ends, jy, jl = jax.vmap(seg_jac)(idx, ys)
        r = ((ends - jnp.roll(ys, -1, axis=0)) / scale).ravel()
        blocks = jy * scale[None, None, :] / scale[None, :, None]        # D^-1 J_i D
        fu = jnp.zeros((m, d, m, d))
        fu = fu.at[jnp.arange(m), :, jnp.arange(m), :].set(blocks)
        fu = fu.at[jnp.arange(m), :, (jnp.arange(m) + 1) % m, :].add(-jnp.eye(d))
        fl = (jl / scale).ravel()
        return r, fu.reshape(m * d, m * d), fl, jy

    def doubled(self) -> "Shooting":
        """The same problem over twice the period (for period-doubled orbits)."""
        return dataclasses.replace(self, revs=2 * self.revs, steps=2 * self.steps, segments=2 * self.segments)

    def monodromy(self, u, lam):
        """Monodromy matrix M = J_{M-1} ... J_0 (SI state coordinates), shape (2 n, 2 n)."""
        return monodromy_from_blocks(self.linearise(u, lam)[3])

    def linearise_with_monodromy(self, u, lam):
        """(F, dF/du, dF/dlam, monodromy): the monodromy as its factors, the segment Jacobians
        (M, 2 n, 2 n) whose product ``J_{M-1} ... J_0`` it is, so that its eigenvalues can be
        taken from them (:func:`jaxgear.analysis.periodic.orbit.product_eigenvalues`)."""
        return self.linearise(u, lam)

    @property
    def sample_count(self) -> int:
        """One sample per segment: the states at the segment starts are the unknowns."""
        return self.segments

    def from_samples(self, y):
        """Unknowns from the states y (segments, 2 n) at the segment starts t_i = i tau / M."""
        return (jnp.asarray(y, float) / self._scale()).ravel()

    def state(self, u, lam):
        return self._states(u)[0]

    def from_state(self, y0, lam):
        """Unknowns of the trajectory from y0 at t = 0: the states reached at the segment starts."""
        return self.one_period(y0, lam)[0]

    def step_rule(self) -> tuple[int, float | None]:
        """(steps per cycle, lowest speed or None) of its marching (see the interface)."""
        return self.steps_per_cycle, self.rpm_min

    def one_period(self, y0, lam):
        """(unknowns of the trajectory from y0 at t = 0, the state one period later): one pass."""
        system, w1, period = self.at(lam)

        def step(y, i):
            y_next = self._segment(system, w1, period, i, y)[0][-1]
            return y_next, y

        end, ys = jax.lax.scan(step, jnp.asarray(y0, float), jnp.arange(self.segments, dtype=float))
        return (ys / self._scale()).ravel(), end

    def trajectory(self, u, lam):
        """Step-end coordinates (mesh deflections m, shaft twists rad) over one period, shape (steps, C)."""
        system, w1, period = self.at(lam)
        _, form = prepare(self.model, system)
        ys = self._states(u)
        idx = jnp.arange(self.segments, dtype=float)

        def rows(yy, e):
            # a coupled form's bearing rows with their left-out modes' part (reported_rows)
            z = coordinates(form, yy, e)
            if form.feed_force is None:          # a torsional form: nothing to add
                return z
            return reported_rows(form, z, mesh_forces(self.model, form, yy, e).force, e.torque)

        def one(i, y):
            ys_i, ends = self._segment(system, w1, period, i, y)
            return jax.vmap(rows)(ys_i, ends)

        z = jax.vmap(one)(idx, ys)
        return z.reshape(-1, z.shape[-1])

    def relative_deflections(self, u, lam):
        """Each mesh's relative deflection ``q - e`` (m) at the step ends over one period,
        shape (steps, meshes): what the backlash law acts on (docs/model.md 4)."""
        return self._relative(u, lam)[0]

    def _relative(self, u, lam):
        """(relative deflections (steps, meshes) m, half backlash (meshes,) m)."""
        system, w1, period = self.at(lam)
        _, form = prepare(self.model, system)
        ys = self._states(u)
        idx = jnp.arange(self.segments, dtype=float)

        def one(i, y):
            ys_i, ends = self._segment(system, w1, period, i, y)
            return jax.vmap(lambda yy, e: mesh_forces(self.model, form, yy, e).relative)(ys_i, ends)

        return jax.vmap(one)(idx, ys).reshape(self.steps, -1), jnp.asarray(form.half_backlash, float)

    def boundary_margins(self, u, lam):
        """How far the orbit's extremes of ``q_j - e_j`` stand from the backlash boundaries
        ``+-b_j`` (m), shape (4 meshes,): per mesh ``(min - b, max - b, min + b, max + b)``.
        A margin through zero is a **grazing** (the orbit touches a boundary: the drive flank
        for the first two, the back flank for the last two). Each extreme is the vertex of
        the parabola through the extreme sample and its two neighbours, so it moves smoothly
        with the orbit (error of order h^3 of the sampled curve's)."""
        d, b = self._relative(u, lam)
        lo, hi = -_peak(-d), _peak(d)
        return jnp.stack([lo - b, hi - b, lo + b, hi + b], axis=1).ravel()

    def samples(self, u, lam):
        """(t (steps,), y (steps, 2 n)): the orbit's states at the step times t = 0, h, ..., tau - h (SI)."""
        system, w1, period = self.at(lam)
        ys = self._states(u)
        idx = jnp.arange(self.segments, dtype=float)
        ends = jax.vmap(lambda i, y: self._segment(system, w1, period, i, y)[0])(idx, ys)
        ends = ends.reshape(-1, ends.shape[-1])
        return jnp.arange(self.steps) * (period / self.steps), jnp.roll(ends, 1, axis=0)

    def rms(self, u, lam):
        z = self.trajectory(u, lam)
        return jnp.sqrt(jnp.mean((z - z.mean(0)) ** 2, axis=0))


def _peak(x):
    """Largest value of each column of the periodic samples x (N, m): the vertex of the
    parabola through the largest sample and its neighbours."""
    n = x.shape[0]
    k = jnp.argmax(x, axis=0)
    cols = jnp.arange(x.shape[1])
    a, c, e = x[(k - 1) % n, cols], x[k, cols], x[(k + 1) % n, cols]
    curv = a - 2 * c + e
    safe = jnp.where(curv < 0, curv, -1.0)
    return c - jnp.where(curv < 0, (e - a) ** 2 / (8 * safe), 0.0)


def rk4_located_steps(model, form, ex_at, y, t0, h, n):
    """``n`` RK4 steps of length h (s) from t0 that end a step at the first contact change.

    Each step is first taken with every mesh held on the branch of the exact law it starts
    on (:func:`jaxgear.model.equations.mesh_forces` ``side``). If a mesh ends on another
    branch, the crossing of the boundary it passed is placed by linear interpolation of its
    relative deflection, ``theta = (r0 - B) / (r0 - r1)``, and the step is redone as two RK4
    steps: theta h on the old branches, then (1 - theta) h with that mesh on its new branch.
    So the step map stays continuous where a contact begins or ends (the contact damper
    switches on exactly at the located instant) instead of jumping when a stage crosses the
    boundary; a second switch in the same step is taken at the next step.

    The excitation at the fixed stage times of every step (its start, midpoint and end) is
    evaluated for all steps at once before the loop; inside it, only the three instants of a
    split step (which depend on the located fraction) are, in one vectorised call. Evaluating
    each instant where the step needs it instead (eleven calls per step) made the loop body
    of the planetary example's orbit Jacobian 21,800 operations (3,600 now) and its orbit
    programs took 11-17 s to compile; the values are the same.

    Args:
        ex_at: t -> :class:`Excitation` at time t (s).
    Returns the n step-end states, shape (n, 2 n).
    """
    law, b, m = model.backlash, form.half_backlash, form.n_mesh
    take = lambda ex, i: jax.tree_util.tree_map(lambda a: a[i], ex)

    def rel(y, e):
        return apply_q(form, y[:form.n])[:m] - e.offset

    def rk4(y, dt, e0, em, e1, side):
        k1 = dynamics(model, form, y, e0, side)
        k2 = dynamics(model, form, y + dt / 2 * k1, em, side)
        k3 = dynamics(model, form, y + dt / 2 * k2, em, side)
        k4 = dynamics(model, form, y + dt * k3, e1, side)
        return y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    # the half-step instants t0 + i h / 2, i = 0..2n, once: step k starts at 2k, ends at 2k + 2
    half = jax.vmap(ex_at)(t0 + jnp.arange(2 * n + 1) * (h / 2))
    fixed = (take(half, slice(0, -1, 2)), take(half, slice(1, None, 2)), take(half, slice(2, None, 2)))

    def step(y, xs):
        k, (e0, em, e1) = xs
        t = t0 + k * h
        r0 = rel(y, e0)
        s0 = law.side(r0, b)
        y1 = rk4(y, h, e0, em, e1, s0)
        r1 = rel(y1, e1)
        s1 = law.side(r1, b)
        switch = s1 != s0
        bound = jnp.where((s0 > 0) | ((s0 == 0) & (s1 > 0)), b, -b)
        den = jnp.where(switch, r0 - r1, 1.0)
        theta = jnp.where(switch, jnp.clip((r0 - bound) / den, 0.0, 1.0), 2.0)
        j = jnp.argmin(theta)
        th = theta[j]
        hit = th <= 1.0
        s_new = s0.at[j].set(jnp.where(s0[j] == 0, jnp.sign(bound[j]), 0.0))
        th = jnp.where(hit, th, 0.5)
        # the split step's own instants: the first part's midpoint and end, the second's midpoint
        split = jax.vmap(ex_at)(t + h * jnp.stack([th / 2, th, (1.0 + th) / 2]))
        ea_m, e_th, eb_m = take(split, 0), take(split, 1), take(split, 2)
        ya = rk4(y, th * h, e0, ea_m, e_th, s0)
        yb = rk4(ya, (1.0 - th) * h, e_th, eb_m, e1, s_new)
        y_next = jnp.where(hit, yb, y1)
        return y_next, y_next

    _, ys = jax.lax.scan(step, y, (jnp.arange(n, dtype=float), fixed))
    return ys


def shooting_like(problem) -> Shooting:
    """``problem`` itself if it is a :class:`Shooting`, else the default shooting problem of the same
    train, model and parameter (for marching and the monodromy of another method's orbits)."""
    if isinstance(problem, Shooting):
        return problem
    spc, rpm_min = problem.step_rule()
    steps = default_steps(problem.system, problem.revs, spc, ze=problem.ze0, rpm_min=rpm_min)
    return Shooting(model=problem.model, system=problem.system, parameter=problem.parameter,
                    rpm=problem.rpm, revs=problem.revs, ze0=problem.ze0,
                    segments=default_segments(problem.revs, steps), steps=steps,
                    located=isinstance(problem.model.backlash, ExactBacklash),
                    steps_per_cycle=int(spc), rpm_min=rpm_min)


def period_map(problem, y, lam):
    """The state one fundamental period after y at t = 0 (the RK4 map of :func:`shooting_like`)."""
    return shooting_like(problem).one_period(y, lam)[1]


def monodromy_at(problem, y0, lam):
    """Monodromy matrix of the period map at the state y0 (t = 0), shape (2 n, 2 n)."""
    sh = shooting_like(problem)
    return monodromy_from_blocks(sh.linearise(sh.from_state(y0, lam), lam)[3])


def monodromy_from_blocks(jy):
    """Product ``J_{M-1} ... J_0`` of the segment Jacobians, shape (M, 2 n, 2 n) -> (2 n, 2 n)."""
    def mul(acc, j):
        return j @ acc, None

    out, _ = jax.lax.scan(mul, jnp.eye(jy.shape[-1], dtype=jy.dtype), jy)
    return out


def steps_per_revolution(system, steps_per_cycle: int = 16, ze: float | None = None,
                         rpm_min: float | None = None) -> int:
    """RK4 steps per input revolution, as the sweeps take them.

    ``steps_per_cycle`` per cycle of the fastest excitation (the highest mesh order or
    Ze), rounded up to whole sweep blocks; with ``rpm_min`` (rev/min, the lowest speed the
    steps will be used at) raised by the sweeps' own rule,
    :func:`jaxgear.analysis.sweep.choose_windows`: the highest natural frequency f_max
    takes at most :data:`jaxgear.analysis.sweep.MAX_STEP_ANGLE` (2.5) rad per step,
    ``2 pi f_max h <= 2.5`` (RK4's stability limit; stiff planet modes need it, where 16
    steps per mesh cycle make the RK4 map diverge). ``ze``: the ripple order to use
    (default the system's; give it where the system is traced).
    """
    train = as_train(system)
    ze = float(np.asarray(train.motor.ze)) if ze is None else float(ze)
    order = max(max(train.mesh_orders), ze)
    per_rev = BLOCKS_PER_REV * int(math.ceil(steps_per_cycle * order / BLOCKS_PER_REV))
    if rpm_min is not None:
        per_rev = max(per_rev, choose_windows(system, [float(rpm_min)],
                                              steps_per_cycle=int(steps_per_cycle)).steps_per_rev)
    return int(per_rev)


def default_steps(system, revs: float, steps_per_cycle: int = 16, ze: float | None = None,
                  rpm_min: float | None = None) -> int:
    """RK4 steps per period: ``steps_per_cycle`` per cycle of the fastest excitation (as the sweeps),
    raised where a stiff mode needs it at ``rpm_min`` (:func:`steps_per_revolution`).
    ``ze``: the ripple order to use (default the system's; give it where the system is traced)."""
    train = as_train(system)
    ze_ = float(np.asarray(train.motor.ze)) if ze is None else float(ze)
    order = max(max(train.mesh_orders), ze_)
    per_rev = steps_per_revolution(system, steps_per_cycle, ze, rpm_min)
    raised = per_rev > steps_per_revolution(system, steps_per_cycle, ze)
    steps = per_rev * revs
    if abs(steps - round(steps)) > 1e-9 * steps:       # a short period: steps per cycle of Ze
        steps = math.ceil((per_rev if raised else steps_per_cycle * order) * revs)
    return int(round(steps))


def default_segments(revs: float, steps: int) -> int:
    """About two segments per input revolution, dividing ``steps``."""
    target = max(1, int(round(2 * revs)))
    divisors = [d for d in range(1, steps + 1) if steps % d == 0]
    return min(divisors, key=lambda d: (abs(d - target), d))


def shooting(system, model: GearTrainModel, *, parameter: str = "rpm", rpm=None, segments=None,
             steps_per_cycle: int = 16, steps=None, located: bool | None = None,
             rpm_min: float | None = None) -> Shooting:
    """The multiple-shooting problem of ``system`` under ``model``.

    Args:
        system: a :class:`GearTrain` or the paper's Drivetrain (SI units), or a coupled
            train (:mod:`jaxgear.model.coupled`: drive-mode models, its modal form with
            the gyroscopic term at each speed; ``rpm_min`` required, since its stiffest
            kept mode sets the step; the reported rows after the meshes are the bearing
            forces, N).
        model: :func:`jaxgear.make_model` (NTI, NTV or 3-DOF; exact or smooth backlash).
        parameter: the continuation parameter: "rpm" (input speed, rev/min) or a design
            parameter name (:func:`jaxgear.analysis.design.set_param`).
        rpm: the input speed (rev/min) when ``parameter`` is not the speed.
        segments: shooting segments (default about two per revolution of the period).
        steps_per_cycle: RK4 steps per cycle of the fastest excitation (16, as the sweeps).
        steps: RK4 steps per period (overrides ``steps_per_cycle`` and ``rpm_min``).
        located: end steps at contact changes (default: with the exact law; see
            :func:`rk4_located_steps`).
        rpm_min: the lowest speed (rev/min) the problem will be solved at: the steps are
            raised as the sweeps raise theirs where the highest natural frequency would
            take more than 2.5 rad per RK4 step there (:func:`steps_per_revolution`; the
            planet modes of a planetary stage). Default: ``rpm`` when the parameter is not
            the speed; continuing in speed, give the low end of the range (``jaxgear
            orbits`` does), else the steps are not raised.
    """
    if isinstance(system, CoupledTrain) and rpm_min is None and steps is None and parameter == "rpm":
        raise ParameterError(f"{system.name}: a coupled train's stiffest kept mode sets the RK4 step;"
                             " give rpm_min, the lowest speed the orbits will be solved at (the steps"
                             " are raised for it as the sweeps raise theirs)")
    parameter = check_parameter(system, parameter)
    system = as_train(system)              # converted once, here: the problem holds the train
    if parameter != "rpm" and rpm is None:
        raise ParameterError(f"parameter = {parameter!r}: give the speed rpm at which it varies")
    if rpm_min is None and parameter != "rpm":
        rpm_min = rpm
    if rpm_min is not None:
        rpm_min = check_value("rpm_min", rpm_min)
        check_speed("rpm_min", rpm_min)
    revs = period_revolutions(system, model)
    if steps is None:
        if steps_per_cycle < 4:
            raise ParameterError(f"steps_per_cycle = {steps_per_cycle}: need at least 4")
        steps = default_steps(system, revs, steps_per_cycle, rpm_min=rpm_min)
        if rpm_min is not None and steps == default_steps(system, revs, steps_per_cycle):
            rpm_min = None                 # not raised: one compiled program whatever the speed
    else:
        rpm_min = None
    if segments is None:
        segments = default_segments(revs, int(steps))
    if int(segments) < 1 or int(steps) % int(segments):
        raise ParameterError(f"segments = {segments}: need a positive divisor of steps = {steps}")
    return Shooting(model=model, system=as_arrays(system), parameter=parameter,
                    rpm=None if rpm is None else float(rpm), revs=revs,
                    ze0=float(np.asarray(as_train(system).motor.ze)), segments=int(segments),
                    steps=int(steps),
                    located=isinstance(model.backlash, ExactBacklash) if located is None else bool(located),
                    steps_per_cycle=int(steps_per_cycle), rpm_min=rpm_min)


__all__ = ["Shooting", "shooting", "shooting_like", "period_map", "monodromy_at", "rk4_located_steps", "monodromy_from_blocks", "default_steps", "default_segments", "steps_per_revolution"]
