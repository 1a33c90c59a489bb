"""Pseudo-arclength continuation and bifurcations of periodic orbits (any method).

Works on any :class:`jaxgear.analysis.periodic.problem.AbstractPeriodicProblem` (multiple
shooting, harmonic balance): the zeros of ``F(u, lam)`` traced as a curve in ``(u, lam)``,
from a first orbit of :func:`jaxgear.analysis.periodic.orbit.periodic_orbit`.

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
  plain products. A shooting problem hands over its monodromy as the segment Jacobians, and
  past |mu|max = 1e6 the multipliers come from those factors
  (:func:`jaxgear.analysis.periodic.orbit.product_eigenvalues`), resolved at any size; for a
  monodromy given as one matrix (harmonic balance), where the largest multiplier exceeds
  :data:`MU_RESOLVED` (1e12) the multipliers near the unit circle are below the eigenvalues'
  rounding and these two tests are skipped.
* A branch may end at a *limit* instead of leaving the range (``on_stall="end"``): the
  parameter converges to a value while the orbit keeps changing, the canard-like families
  that the paper's TE tables make at the ends of the Fig. 2 branches (docs/model.md 10).

The arclength uses scaled unknowns ``z = (u, lam / lam_scale)`` and the norm
``|z|^2 = |u|^2 / size + (lam / lam_scale)^2``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import jax.numpy as jnp
import numpy as np

from ..._errors import ParameterError, SolverError
from ..._runtime import compile_seconds
from .compiled import _from_state, _linearise, _margins, _rms, _state
from .newton import newton
from .orbit import Orbit, _names, _sorted_multipliers, monodromy_matrix, periodic_orbit
from ...model.graph import as_train
from .problem import SPEED, AbstractPeriodicProblem, check_value

BIFURCATION_KINDS = ("fold", "period-doubling", "neimark-sacker")
#: Largest multiplier modulus at which period doublings and Neimark-Sacker points are still
#: tested. The monodromy is a product of segment Jacobians; its eigenvalues carry absolute
#: errors of about 1e-16 |mu|max, so beyond 1e12 a multiplier near the unit circle is not
#: resolved (the unstable Fig. 2 middle branch with the TE tables has |mu| up to 1e38 over
#: 20.5 rev) and its test function would change sign at random.
MU_RESOLVED = 1e12
#: The kind of the :class:`Bifurcation` that marks a branch's end at a limit (``on_stall="end"``).
LIMIT = "limit"
#: The kind of the :class:`Bifurcation` where an orbit touches a backlash boundary.
GRAZING = "grazing"
#: The boundary each of a mesh's four margins (:meth:`Shooting.boundary_margins`) watches:
#: (flank, extreme of q - e that touches it).
GRAZING_SIDES = (("drive", "min"), ("drive", "max"), ("back", "min"), ("back", "max"))


# ---- results ---------------------------------------------------------------------------
@dataclass
class Bifurcation:
    """A bifurcation refined on a branch (NumPy, SI).

    Attributes:
        kind: "fold", "period-doubling", "neimark-sacker", "grazing" (the orbit's lowest or
            highest relative deflection q - e touches a backlash boundary +-b: a contact
            begins or ends somewhere on the orbit), or "limit" (the branch's end
            at a limit of the parameter, ``on_stall="end"``; ``test`` is then the spread of
            the parameter over the stalled points).
        value: parameter value at the crossing (rpm: rev/min).
        rms: rms of the coordinates there, shape (C,).
        multipliers: Floquet multipliers there (one is +1, -1, or a pair on |mu| = 1).
        u, tangent: unknowns and unit tangent (u part, lam part scaled) of the branch there.
        index: the crossing lies between branch points ``index`` and ``index + 1``.
        test: the test function's value at the refined point (near zero; for a grazing the
            margin in m).
        mesh, flank, extreme: for a grazing, the mesh's name, the boundary ("drive": q - e
            = b, "back": q - e = -b) and which extreme of q - e touches it ("min", "max");
            empty otherwise.
    """

    kind: str
    value: float
    rms: np.ndarray
    multipliers: np.ndarray
    u: np.ndarray
    tangent: np.ndarray
    index: int
    test: float
    mesh: str = ""
    flank: str = ""
    extreme: str = ""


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
        """Newton on (F = 0, <w t, z - z_pred> = 0); (z, iterations, residual history, the
        linearisation (r, fu, fl, monodromy) at z) or None when it fails."""
        wt = self.w * t

        def linearise(z):
            r, fu, fl, mono = self.lin(z)
            a = np.vstack([np.hstack([fu, fl[:, None]]), wt[None, :]])
            rhs = np.concatenate([r, [np.sum(wt * (z - z_pred))]])
            return r, a, rhs, (r, fu, fl, mono)

        try:
            z, info = newton(linearise, z_pred, tol=self.tol, max_iter=self.max_iter,
                             where="arclength corrector", min_iterations=1)
        except SolverError:
            return None
        return z, info.iterations, info.residual_norms, info.linearisation[3]


def _tests(t, mu, factored=False):
    """(fold, period-doubling, Neimark-Sacker) test functions at a point; the last two NaN (not
    tested) where the largest multiplier exceeds :data:`MU_RESOLVED`, unless the multipliers
    came from the monodromy's factors (``factored``: resolved at any size)."""
    if not factored and np.max(np.abs(mu)) > MU_RESOLVED:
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
    lam = z[-1] * curve.s
    test = _tests(t, mu, factored=np.ndim(mono) == 3)
    if hasattr(curve.p, "boundary_margins"):            # shooting: the grazing margins too
        test = np.concatenate([test, np.asarray(_margins(curve.p, jnp.asarray(z[:-1]), jnp.asarray(lam)))])
    return {"z": z, "t": t, "mu": mu, "it": it, "res": res, "lam": lam, "test": test}


def _kind(curve, k):
    """(kind, mesh, flank, extreme) of test function k of :func:`_point`."""
    if k < len(BIFURCATION_KINDS):
        return BIFURCATION_KINDS[k], "", "", ""
    j, side = divmod(k - len(BIFURCATION_KINDS), len(GRAZING_SIDES))
    return (GRAZING, as_train(curve.p.system).mesh_names[j]) + GRAZING_SIDES[side]


def _detect(curve, pa, pb, index, step):
    found = []
    for k in range(len(pa["test"])):
        ta, tb = pa["test"][k], pb["test"][k]
        if not (np.isfinite(ta) and np.isfinite(tb)):
            continue
        kind, mesh, flank, extreme = _kind(curve, k)
        if kind == GRAZING:
            if (ta >= 0) == (tb >= 0):      # a margin exactly 0 counts as outside: one crossing
                continue
        elif np.sign(ta) * np.sign(tb) > 0:
            continue
        bf = _refine(curve, pa, step, k, ta, tb)
        if bf is None:
            continue
        if kind == "neimark-sacker" and not _is_ns(bf["mu"]):
            continue
        found.append(Bifurcation(kind=kind, value=float(bf["lam"]), rms=None, multipliers=bf["mu"],
                                 u=bf["z"][:-1], tangent=bf["t"], index=index, test=float(bf["test"][k]),
                                 mesh=mesh, flank=flank, extreme=extreme))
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
    big = problem.doubled()            # ParameterError where the method has no doubled problem
    lam = bifurcation.value
    mono = monodromy_matrix(_linearise(problem, jnp.asarray(bifurcation.u), jnp.asarray(lam))[3])
    mu, vec = np.linalg.eig(mono)
    k = int(np.argmin(np.abs(mu + 1.0)))
    v = np.real(vec[:, k])
    y0 = np.asarray(_state(problem, jnp.asarray(bifurcation.u), jnp.asarray(lam)))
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


__all__ = ["OrbitBranch", "Bifurcation", "continue_orbits", "switch_branch", "default_scale",
           "BIFURCATION_KINDS", "LIMIT", "MU_RESOLVED"]
