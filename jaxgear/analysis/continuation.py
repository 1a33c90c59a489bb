"""Newton, pseudo-arclength continuation and bifurcations of periodic orbits (any method).

Works on any :class:`jaxgear.analysis.periodic.AbstractPeriodicProblem` (multiple
shooting, harmonic balance): the zeros of ``F(u, lam)`` traced as a curve in ``(u, lam)``.

* :func:`periodic_orbit`: one orbit at a fixed parameter value (march, then Newton).
* :func:`continue_orbits`: pseudo-arclength continuation (Keller): predictor along the
  tangent, corrector on ``F = 0`` and ``<t, z - z_pred> = 0``, step length adapted to the
  Newton iteration count, through folds. Stability from the Floquet multipliers of
  every point.
* Bifurcations between two points are detected by sign changes of test functions and
  refined to the crossing by a secant (Illinois) search along the arclength, each trial a
  corrector solve (docs/model.md 10):

  - fold (a multiplier through +1): the parameter component of the tangent, t_lam;
  - period doubling (through -1): ``prod (1 + mu_i) / (1 + |mu_i|)``;
  - Neimark-Sacker (a complex pair through |mu| = 1):
    ``prod_{i<j} (1 - mu_i mu_j) / (1 + |mu_i mu_j|)``, kept only if the refined point has
    a complex pair on the unit circle (the product also vanishes at neutral saddles,
    mu_i mu_j = 1 with real multipliers).

  Each factor is bounded by 1, so the products do not overflow; the zeros are those of the
  plain products. Where the largest multiplier exceeds :data:`MU_RESOLVED` (1e12) the
  multipliers near the unit circle are below the eigenvalues' rounding and these two tests
  are skipped (an orbit that unstable cannot be reached by a sweep anyway).
* A branch may end at a *limit* instead of leaving the range (``on_stall="end"``): the
  parameter converges to a value while the orbit keeps changing, the canard-like families
  that the paper's TE tables make at the ends of the Fig. 2 branches (docs/model.md 10).

The arclength uses scaled unknowns ``z = (u, lam / lam_scale)`` and the norm
``|z|^2 = |u|^2 / size + (lam / lam_scale)^2``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, SolverError
from .._runtime import compile_seconds
from ..model.equations import static_equilibrium
from ..model.graph import as_train
from .periodic import SPEED, AbstractPeriodicProblem, check_value

BIFURCATION_KINDS = ("fold", "period-doubling", "neimark-sacker")
#: Largest multiplier modulus at which period doublings and Neimark-Sacker points are still
#: tested. The monodromy is a product of segment Jacobians; its eigenvalues carry absolute
#: errors of about 1e-16 |mu|max, so beyond 1e12 a multiplier near the unit circle is not
#: resolved (the unstable Fig. 2 middle branch with the TE tables has |mu| up to 1e38 over
#: 20.5 rev) and its test function would change sign at random.
MU_RESOLVED = 1e12
#: The kind of the :class:`Bifurcation` that marks a branch's end at a limit (``on_stall="end"``).
LIMIT = "limit"


# ---- compiled pieces (one program per problem structure) -------------------------------
@eqx.filter_jit
def _linearise(problem, u, lam):
    out = problem.linearise(u, lam)
    r, fu, fl = out[:3]
    mono = _monodromy_of(problem, u, lam, out)
    return r, fu, fl, mono


def _monodromy_of(problem, u, lam, out):
    if len(out) > 3:
        from .shooting import monodromy_from_blocks

        return monodromy_from_blocks(out[3])
    return problem.monodromy(u, lam)


@eqx.filter_jit
def _rms(problem, u, lam):
    return problem.rms(u, lam)


@eqx.filter_jit
def _state(problem, u, lam):
    return problem.state(u, lam)


@eqx.filter_jit
def _from_state(problem, y0, lam):
    return problem.from_state(y0, lam)


@eqx.filter_jit
def _one_period(problem, y0, lam):
    """(shooting unknowns from y0, the state one period later): one pass of the RK4 map."""
    from .shooting import shooting_like

    return shooting_like(problem).one_period(y0, lam)


def _march_states(problem, y, lam, periods):
    """(y after ``periods`` periods, the shooting unknowns of the last one) with one compiled pass."""
    u = None
    for _ in range(periods):
        u, y = _one_period(problem, y, lam)
    return y, u


def march(problem: AbstractPeriodicProblem, y0, value, periods: int = 1):
    """The state (SI) after ``periods`` fundamental periods from the state y0 at t = 0, with the
    RK4 map of :func:`jaxgear.analysis.shooting.shooting_like` (one compiled pass per period)."""
    lam = check_value(problem.parameter, value)
    if int(periods) < 0:
        raise ParameterError(f"periods = {periods}: must be >= 0")
    return np.asarray(_march_states(problem, jnp.asarray(y0, float), jnp.asarray(lam, float), int(periods))[0])


# ---- results ---------------------------------------------------------------------------
@dataclass
class Orbit:
    """One periodic orbit (NumPy results, SI units).

    Attributes:
        parameter: the parameter's name ("rpm" or a design name); value: its value.
        u: the unknowns of the method; state: y = (x, x') at t = 0, shape (2 n,).
        rms: rms about the mean of (mesh deflections m, shaft twists rad), shape (C,).
        multipliers: Floquet multipliers (complex), largest modulus first, shape (2 n,).
        stable: every multiplier inside the unit circle.
        iterations: Newton iterations; residuals: the residual norm (max abs, scaled)
            before each iteration and after the last, shape (iterations + 1,).
        names: coordinate names of ``rms``.
    """

    parameter: str
    value: float
    u: np.ndarray
    state: np.ndarray
    rms: np.ndarray
    multipliers: np.ndarray
    stable: bool
    iterations: int
    residuals: np.ndarray
    names: tuple = ()


@dataclass
class Bifurcation:
    """A bifurcation refined on a branch (NumPy, SI).

    Attributes:
        kind: "fold", "period-doubling", "neimark-sacker", or "limit" (the branch's end
            at a limit of the parameter, ``on_stall="end"``; ``test`` is then the spread of
            the parameter over the stalled points).
        value: parameter value at the crossing (rpm: rev/min).
        rms: rms of the coordinates there, shape (C,).
        multipliers: Floquet multipliers there (one is +1, -1, or a pair on |mu| = 1).
        u, tangent: unknowns and unit tangent (u part, lam part scaled) of the branch there.
        index: the crossing lies between branch points ``index`` and ``index + 1``.
        test: the test function's value at the refined point (near zero).
    """

    kind: str
    value: float
    rms: np.ndarray
    multipliers: np.ndarray
    u: np.ndarray
    tangent: np.ndarray
    index: int
    test: float


@dataclass
class OrbitBranch:
    """A branch of periodic orbits from :func:`continue_orbits` (NumPy, SI; in the order traced).

    Attributes:
        parameter: "rpm" or a design parameter name; values: its values, shape (P,).
        rms: shape (P, C); stable: shape (P,); multipliers: shape (P, 2 n), largest first.
        states: y(0) of each orbit, shape (P, 2 n); u: the unknowns, shape (P, size).
        iterations: Newton iterations per point, shape (P,); residuals: final residual
            norm per point (max abs, scaled), shape (P,).
        arclength: cumulative arclength (scaled norm), shape (P,).
        bifurcations: :class:`Bifurcation` list, in the order met.
        names: coordinate names of ``rms``; method: "shooting" or "hbm".
        lam_scale: the parameter's scale in the arclength norm.
        corners: parameter values where the branch turned a corner (exact backlash).
        end: "range" (the branch left the range) or "limit" (it ended at a limit, the last
            of ``bifurcations``: ``on_stall="end"`` of :func:`continue_orbits`).
        timing_s: {"total", "compile"} (s).
    """

    parameter: str
    values: np.ndarray
    rms: np.ndarray
    stable: np.ndarray
    multipliers: np.ndarray
    states: np.ndarray
    u: np.ndarray
    iterations: np.ndarray
    residuals: np.ndarray
    arclength: np.ndarray
    bifurcations: list = field(default_factory=list)
    names: tuple = ()
    method: str = ""
    lam_scale: float = 1.0
    corners: np.ndarray = None
    end: str = "range"
    timing_s: dict = field(default_factory=dict)

    def folds(self):
        return [b for b in self.bifurcations if b.kind == "fold"]

    def at(self, value, stable=None):
        """Indices of the points whose segment brackets ``value`` (linear interpolation points)."""
        out = []
        v = self.values
        for i in range(len(v) - 1):
            if (v[i] - value) * (v[i + 1] - value) <= 0 and (stable is None or
                                                             (self.stable[i] == stable and self.stable[i + 1] == stable)):
                out.append(i)
        return out


def _sorted_multipliers(mono):
    mu = np.linalg.eigvals(np.asarray(mono))
    return mu[np.argsort(-np.abs(mu), kind="stable")]


def _names(problem):
    return tuple(as_train(problem.system).coordinate_names(problem.model.grounded))


# ---- Newton at fixed parameter ---------------------------------------------------------
def _newton_fixed(problem, u, lam, tol, max_iter):
    res = []
    for it in range(max_iter + 1):
        r, fu, _, mono = _linearise(problem, jnp.asarray(u), jnp.asarray(lam, float))
        r = np.asarray(r)
        res.append(float(np.max(np.abs(r))))
        if not np.isfinite(res[-1]):
            raise SolverError(f"Newton at {problem.parameter} = {lam:g}: the residual became non-finite"
                              " (the integration diverged: use more steps_per_cycle, or a better start)")
        if res[-1] < tol:
            return u, it, np.asarray(res), mono
        if it == max_iter:
            break
        try:
            u = u - np.linalg.solve(np.asarray(fu), r)
        except np.linalg.LinAlgError:
            raise SolverError(f"Newton at {problem.parameter} = {lam:g}: the Jacobian is singular (a fold"
                              " or a branch point here; continue through it instead)") from None
    raise SolverError(f"Newton at {problem.parameter} = {lam:g} did not converge in {max_iter} iterations"
                      f" (residual {res[-1]:.3g}, tolerance {tol:g})")


def periodic_orbit(problem: AbstractPeriodicProblem, value, *, y0=None, u0=None, march: int = 2,
                   tol: float = 1e-9, max_iter: int = 12) -> Orbit:
    """The periodic orbit at parameter value ``value``: march ``march`` periods from y0, then Newton.

    Args:
        problem: a shooting or harmonic-balance problem.
        value: the parameter's value (rpm: rev/min).
        y0: initial state at t = 0 (SI), default the static equilibrium; ignored with ``u0``.
        u0: initial unknowns (e.g. a neighbouring orbit's).
        march: fundamental periods to march from y0 first (stable orbits converge on
            their own; 0 to start Newton from y0 directly, e.g. for an unstable orbit).
        tol: Newton tolerance on the scaled residual (max abs; shooting: um and 1e-2 m/s).
    """
    lam = check_value(problem.parameter, value)
    if u0 is None:
        y = jnp.asarray(static_equilibrium(problem.model, problem.system) if y0 is None else y0, float)
        if y.shape != (2 * problem.n,) or not np.all(np.isfinite(np.asarray(y))):
            raise ParameterError(f"y0: need finite values of shape ({2 * problem.n},), got {tuple(y.shape)}")
        from .shooting import Shooting

        lam_ = jnp.asarray(lam, float)
        if isinstance(problem, Shooting):
            # the last marched period's own unknowns are the guess (one compiled pass in all)
            y_prev, u0 = _march_states(problem, y, lam_, max(int(march), 1))
        else:
            y, _ = _march_states(problem, y, lam_, int(march))
            u0 = _from_state(problem, y, lam_)
    u = np.asarray(u0, float)
    if u.shape != (problem.size,):
        raise ParameterError(f"u0: need shape ({problem.size},), got {u.shape}")
    u, it, res, mono = _newton_fixed(problem, u, lam, tol, max_iter)
    mu = _sorted_multipliers(mono)
    return Orbit(parameter=problem.parameter, value=lam, u=np.asarray(u),
                 state=np.asarray(_state(problem, jnp.asarray(u), jnp.asarray(lam))),
                 rms=np.asarray(_rms(problem, jnp.asarray(u), jnp.asarray(lam))), multipliers=mu,
                 stable=bool(np.all(np.abs(mu) < 1)), iterations=it, residuals=res, names=_names(problem))


# ---- pseudo-arclength ------------------------------------------------------------------
class _Curve:
    """Scaled unknowns z = (u, lam / lam_scale) and the corrector on the curve F = 0."""

    def __init__(self, problem, lam_scale, tol, max_iter):
        self.p = problem
        self.s = float(lam_scale)
        self.tol = tol
        self.max_iter = max_iter
        self.w = np.concatenate([np.full(problem.size, 1.0 / problem.size), [1.0]])

    def lin(self, z):
        r, fu, fl, mono = _linearise(self.p, jnp.asarray(z[:-1]), jnp.asarray(z[-1] * self.s))
        return np.asarray(r), np.asarray(fu), np.asarray(fl) * self.s, mono

    def tangent(self, fu, fl, t_prev):
        a = np.vstack([np.hstack([fu, fl[:, None]]), (self.w * t_prev)[None, :]])
        b = np.zeros(a.shape[0])
        b[-1] = 1.0
        try:
            t = np.linalg.solve(a, b)
        except np.linalg.LinAlgError:          # t_prev orthogonal to the curve: use the null vector
            t = self.null_tangent(fu, fl)
            t = t if np.sum(self.w * t * t_prev) >= 0 else -t
        return t / np.sqrt(np.sum(self.w * t * t))

    def null_tangent(self, fu, fl):
        """Tangent from the SVD null vector (no previous tangent)."""
        a = np.hstack([fu, fl[:, None]]) * (1.0 / np.sqrt(self.w))[None, :]
        v = np.linalg.svd(a)[2][-1] / np.sqrt(self.w)
        return v / np.sqrt(np.sum(self.w * v * v))

    def correct(self, z_pred, t):
        """Newton on (F = 0, <w t, z - z_pred> = 0); (z, iterations, residual history) or None."""
        z = z_pred.copy()
        res = []
        for it in range(self.max_iter + 1):
            r, fu, fl, mono = self.lin(z)
            res.append(float(np.max(np.abs(r))))
            if not np.isfinite(res[-1]):
                return None
            if res[-1] < self.tol and it > 0:
                return z, it, res, (r, fu, fl, mono)
            if it == self.max_iter:
                return None
            a = np.vstack([np.hstack([fu, fl[:, None]]), (self.w * t)[None, :]])
            rhs = np.concatenate([r, [np.sum(self.w * t * (z - z_pred))]])
            try:
                dz = np.linalg.solve(a, -rhs)
            except np.linalg.LinAlgError:
                return None
            z = z + dz
        return None


def _tests(t, mu):
    """(fold, period-doubling, Neimark-Sacker) test functions at a point; the last two NaN (not
    tested) where the largest multiplier exceeds :data:`MU_RESOLVED`."""
    if np.max(np.abs(mu)) > MU_RESOLVED:
        return np.array([t[-1], np.nan, np.nan])
    pd = float(np.real(np.prod((1.0 + mu) / (1.0 + np.abs(mu)))))
    i, j = np.triu_indices(mu.size, 1)
    pair = mu[i] * mu[j]
    ns = float(np.real(np.prod((1.0 - pair) / (1.0 + np.abs(pair)))))
    return np.array([t[-1], pd, ns])


def _is_ns(mu, tol=1e-3):
    c = np.abs(mu.imag) > 1e-8
    return bool(np.any(c & (np.abs(np.abs(mu) - 1.0) < tol)))


def default_scale(parameter: str, value: float) -> float:
    """Scale of the parameter in the arclength: 1000 rev/min for the speed, else |value| (or 1)."""
    if parameter == SPEED:
        return 1000.0
    return abs(value) if value != 0 else 1.0


def continue_orbits(problem: AbstractPeriodicProblem, start, stop, *, orbit: Orbit | None = None,
                    y0=None, ds: float = 0.05, ds_min: float = 1e-5, ds_max: float = 2.0,
                    max_points: int = 400, tol: float = 1e-9, max_iter: int = 8,
                    lam_scale: float | None = None, detect: bool = True, progress=None, min_cos: float = 0.99,
                    max_halvings: int = 5, corner_cos: float = 0.7,
                    stall_points: int = 100, on_stall: str = "raise",
                    method: str = "", tangent=None, bounds=None) -> OrbitBranch:
    """Pseudo-arclength continuation of periodic orbits from ``start`` until the parameter leaves
    [min(start, stop), max(start, stop)] (through folds: the branch may turn back and forth).

    Args:
        problem: the periodic problem (its ``parameter`` is continued).
        start, stop: the parameter range (rpm: rev/min); the branch starts at ``start``
            heading towards ``stop``.
        orbit: the first orbit (default :func:`periodic_orbit` at ``start`` from ``y0``).
        ds, ds_min, ds_max: first, smallest and largest arclength step (scaled norm).
        max_points: stop after this many points (SolverError if the range was not left:
            raise it to trace a longer branch).
        stall_points: a stall is this many points within 1e-4 lam_scale of one value.
        on_stall: "raise" (SolverError at a stall) or "end": the branch ends there at a
            limit (a :class:`Bifurcation` of kind ``"limit"``, ``OrbitBranch.end == "limit"``),
            as it does when the corrector fails after the last 10 points stayed within
            1e-4 lam_scale: a canard-like family (docs/model.md 10).
        min_cos, max_halvings, corner_cos: step control (docs/model.md 10).
        tol, max_iter: corrector tolerance (scaled residual) and iterations.
        lam_scale: the parameter's scale in the arclength (:func:`default_scale`).
        detect: detect and refine bifurcations.
        progress: callable(points, value) after every point, or None.
        bounds: (lo, hi), the range to stay in if not [min(start, stop), max(start, stop)].
        tangent: the first tangent (scaled unknowns, as :attr:`Bifurcation.tangent`); default
            the null vector of the Jacobian, heading towards ``stop``.

    Returns:
        :class:`OrbitBranch` in the order traced, with its bifurcations.
    """
    t0, c0 = time.perf_counter(), compile_seconds()
    if on_stall not in ("raise", "end"):
        raise ParameterError(f"on_stall {on_stall!r}: 'raise' or 'end'")
    a, b = check_value(problem.parameter, start), check_value(problem.parameter, stop)
    if a == b:
        raise ParameterError(f"{problem.parameter} range {a:g}:{b:g} is empty")
    lo, hi = (min(a, b), max(a, b)) if bounds is None else (float(min(bounds)), float(max(bounds)))
    scale = default_scale(problem.parameter, a) if lam_scale is None else float(lam_scale)
    if orbit is None:
        orbit = periodic_orbit(problem, a, y0=y0, tol=tol)
    curve = _Curve(problem, scale, tol, max_iter)
    z = np.concatenate([orbit.u, [orbit.value / scale]])
    r, fu, fl, mono = curve.lin(z)
    if tangent is None:
        t = curve.null_tangent(fu, fl)
        if t[-1] * (b - a) < 0:
            t = -t
    else:
        t = curve.tangent(fu, fl, np.asarray(tangent, float))
    pts = [_point(curve, z, t, mono, orbit.iterations, float(np.max(np.abs(r))))]
    arc = [0.0]
    bifs = []
    step = float(ds)
    fails, angled, corners = 0, [], []
    end = "range"

    def stalled(count):
        recent = [q["lam"] for q in pts[-count:]]
        return len(recent) == count and max(recent) - min(recent) < 1e-4 * scale

    def limit():
        p = pts[-1]
        recent = [q["lam"] for q in pts[-stall_points:]]
        return Bifurcation(kind=LIMIT, value=float(p["lam"]), rms=None, multipliers=p["mu"], u=p["z"][:-1],
                           tangent=p["t"], index=len(pts) - 1, test=float(max(recent) - min(recent)))

    def attempt(z_prev, t_prev, h):
        """(z, iterations, residuals, monodromy, tangent, cos) or None if the corrector failed."""
        out = curve.correct(z_prev + h * t_prev, t_prev)
        if out is None:
            return None
        z_new, it, res, (r, fu, fl, mono) = out
        t_new = curve.tangent(fu, fl, t_prev)
        return z_new, it, res, mono, t_new, float(np.sum(curve.w * t_new * t_prev))

    while True:
        if len(pts) >= max_points:
            raise SolverError(f"continuation: {max_points} points without leaving {problem.parameter}"
                              f" in [{lo:g}, {hi:g}] (now at {pts[-1]['lam']:g}); raise max_points")
        z_prev, t_prev = pts[-1]["z"], pts[-1]["t"]
        got = attempt(z_prev, t_prev, step)
        if got is None or got[-1] <= min_cos:
            fails += 1
            if got is not None:
                angled.append((step, got))
            if fails <= max_halvings and step * 0.5 >= ds_min:
                step *= 0.5
                continue
            # the tangent turned by the same angle however short the step: a corner of the
            # piecewise-smooth branch of the exact law (docs/model.md 10); take the shortest step
            if len(angled) >= 2 and angled[-1][0] < angled[0][0] and angled[-1][1][-1] > corner_cos \
                    and abs(angled[-1][1][-1] - angled[-2][1][-1]) < 0.02:
                step, got = angled[-1]
                corners.append(float(got[0][-1] * scale))
            elif on_stall == "end" and stalled(min(10, stall_points)):
                bifs.append(limit())
                end = "limit"
                break
            else:
                raise SolverError(f"continuation stalled at {problem.parameter} = {pts[-1]['lam']:g}:"
                                  f" the corrector failed down to the step {step:.3g}")
        fails, angled = 0, []
        z_new, it, res, mono, t_new, _ = got
        p = _point(curve, z_new, t_new, mono, it, res[-1])
        if detect:
            bifs.extend(_detect(curve, pts[-1], p, len(pts) - 1, step))
        pts.append(p)
        arc.append(arc[-1] + step)
        if progress is not None:
            progress(len(pts), p["lam"])
        if not (lo <= p["lam"] <= hi):
            break
        if stalled(stall_points):
            if on_stall == "end":
                bifs.append(limit())
                end = "limit"
                break
            raise SolverError(
                f"continuation: the last {stall_points} points all lie within {1e-4 * scale:g} of"
                f" {problem.parameter} = {p['lam']:.6g} while the orbit keeps changing (largest |mu| ="
                f" {abs(p['mu'][0]):.3g}): a canard-like family, as the paper's TE tables make at the"
                " ends of the Fig. 2 branches (docs/model.md 10); end the branch there (on_stall='end',"
                " or frequency_response for every branch of the band)")
        step = float(np.clip(step * (1.5 if it <= 3 else 1.0 if it <= 5 else 0.5), ds_min, ds_max))
    lam = np.array([q["lam"] for q in pts])
    u = np.array([q["z"][:-1] for q in pts])
    rms = np.array([np.asarray(_rms(problem, jnp.asarray(ui), jnp.asarray(li))) for ui, li in zip(u, lam)])
    states = np.array([np.asarray(_state(problem, jnp.asarray(ui), jnp.asarray(li))) for ui, li in zip(u, lam)])
    for bf in bifs:
        bf.rms = np.asarray(_rms(problem, jnp.asarray(bf.u), jnp.asarray(bf.value)))
    mu = np.array([q["mu"] for q in pts])
    return OrbitBranch(parameter=problem.parameter, values=lam, rms=rms,
                       stable=np.all(np.abs(mu) < 1, axis=1), multipliers=mu, states=states, u=u,
                       iterations=np.array([q["it"] for q in pts]),
                       residuals=np.array([q["res"] for q in pts]), arclength=np.array(arc),
                       bifurcations=bifs, names=_names(problem), method=method, lam_scale=scale,
                       corners=np.asarray(corners), end=end,
                       timing_s={"total": time.perf_counter() - t0, "compile": compile_seconds() - c0})


def _point(curve, z, t, mono, it, res):
    mu = _sorted_multipliers(mono)
    return {"z": z, "t": t, "mu": mu, "it": it, "res": res, "lam": z[-1] * curve.s, "test": _tests(t, mu)}


def _detect(curve, pa, pb, index, step):
    found = []
    for k, kind in enumerate(BIFURCATION_KINDS):
        ta, tb = pa["test"][k], pb["test"][k]
        if not (np.isfinite(ta) and np.isfinite(tb)) or np.sign(ta) * np.sign(tb) > 0:
            continue
        bf = _refine(curve, pa, step, k, ta, tb)
        if bf is None:
            continue
        if kind == "neimark-sacker" and not _is_ns(bf["mu"]):
            continue
        found.append(Bifurcation(kind=kind, value=float(bf["lam"]), rms=None, multipliers=bf["mu"],
                                 u=bf["z"][:-1], tangent=bf["t"], index=index, test=float(bf["test"][k])))
    return found


def _refine(curve, pa, step, k, fa, fb, max_iter=30, rtol=1e-12):
    """Illinois search for the arclength sigma in (0, step) where test k vanishes."""
    sa, sb = 0.0, step
    best = None
    for _ in range(max_iter):
        s = sb - fb * (sb - sa) / (fb - fa) if fb != fa else 0.5 * (sa + sb)
        if not (min(sa, sb) < s < max(sa, sb)):
            s = 0.5 * (sa + sb)
        out = curve.correct(pa["z"] + s * pa["t"], pa["t"])
        if out is None:
            return best
        z, it, res, (r, fu, fl, mono) = out
        t = curve.tangent(fu, fl, pa["t"])
        best = _point(curve, z, t, mono, it, res[-1])
        fs = best["test"][k]
        if fs == 0 or abs(s - sb) < rtol * step:
            break
        if fs * fb < 0:
            sa, fa = sb, fb
        else:
            fa *= 0.5          # Illinois: halve the stale end's value
        sb, fb = s, fs
    return best


def switch_branch(problem, bifurcation: Bifurcation, lo, hi, *, amplitude: float = 0.05, **kwargs) -> OrbitBranch:
    """The period-doubled branch born at a period doubling, continued while the parameter stays
    in [lo, hi] (it often closes on another period doubling of the same branch).

    On the doubled period the period doubling is a branch point: the old orbit, run twice, and
    the new one cross there, the new one leaving along the eigenvector v of the multiplier
    -1 (Kuznetsov, Elements of Applied Bifurcation Theory, 10.3). The first point is the
    corrector solve from the old orbit pushed by ``amplitude`` along the lift of v (scaled
    unknowns), with the arclength constraint holding that push; continuation follows
    (``kwargs`` as :func:`continue_orbits`).

    Returns the :class:`OrbitBranch` of the doubled problem (period 2 tau_f).
    """
    if bifurcation.kind != "period-doubling":
        raise ParameterError(f"switch_branch: the bifurcation is a {bifurcation.kind}, not a period doubling")
    if not hasattr(problem, "doubled"):
        raise ParameterError("switch_branch needs a shooting problem (jaxgear.shooting)")
    lam = bifurcation.value
    mono = np.asarray(_linearise(problem, jnp.asarray(bifurcation.u), jnp.asarray(lam))[3])
    mu, vec = np.linalg.eig(mono)
    k = int(np.argmin(np.abs(mu + 1.0)))
    v = np.real(vec[:, k])
    y0 = np.asarray(_state(problem, jnp.asarray(bifurcation.u), jnp.asarray(lam)))
    big = problem.doubled()
    u_old = np.asarray(_from_state(big, jnp.asarray(y0), jnp.asarray(lam)))
    eps = 1e-6 * np.max(np.abs(v)) ** -1 * np.max(np.abs(y0[: big.n])) if np.any(y0) else 1e-9
    u_pert = np.asarray(_from_state(big, jnp.asarray(y0 + eps * v), jnp.asarray(lam)))
    d = u_pert - u_old
    scale = default_scale(problem.parameter, lam) if kwargs.get("lam_scale") is None else kwargs["lam_scale"]
    curve = _Curve(big, scale, kwargs.get("tol", 1e-9), kwargs.get("max_iter", 8))
    t = np.concatenate([d, [0.0]])
    t = t / np.sqrt(np.sum(curve.w * t * t))
    z_old = np.concatenate([u_old, [lam / scale]])
    out = curve.correct(z_old + amplitude * t, t)
    if out is None:
        raise SolverError(f"switch_branch: no doubled orbit found next to the period doubling at {lam:g}")
    z, it, res, (r, fu, fl, mono2) = out
    mu2 = _sorted_multipliers(mono2)
    first = Orbit(parameter=big.parameter, value=float(z[-1] * scale), u=z[:-1],
                  state=np.asarray(_state(big, jnp.asarray(z[:-1]), jnp.asarray(z[-1] * scale))),
                  rms=np.asarray(_rms(big, jnp.asarray(z[:-1]), jnp.asarray(z[-1] * scale))),
                  multipliers=mu2, stable=bool(np.all(np.abs(mu2) < 1)), iterations=it,
                  residuals=np.asarray(res), names=_names(big))
    t_new = curve.tangent(fu, fl, t)
    stop = hi if t_new[-1] >= 0 else lo
    if not lo <= first.value <= hi:
        raise ParameterError(f"switch_branch: the period doubling at {first.value:g} is outside [{lo:g}, {hi:g}]")
    return continue_orbits(big, first.value, stop, orbit=first, tangent=t_new, bounds=(lo, hi), **kwargs)


__all__ = ["Orbit", "OrbitBranch", "Bifurcation", "periodic_orbit", "continue_orbits", "switch_branch", "march",
           "default_scale", "BIFURCATION_KINDS", "LIMIT"]
