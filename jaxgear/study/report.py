"""The report of a design study: statistics and figures of a study's Dataset.

A design study (:mod:`jaxgear.study`) sweeps many sampled designs of one drivetrain up
and down over one speed grid and stores the results as an :class:`xarray.Dataset`
(dimensions ``design``, ``branch`` ("up", "down"), ``rpm`` (rev/min), ``coordinate``,
``mesh``, ``param``; variables ``rms``, ``p2p`` (m or rad), ``max_force_ratio``,
``separated_fraction``, ``motion``, ``force_rms`` (N), ``values`` (SI units),
``complete``; optional ``objective`` and ``gradient``; JSON attributes ``sampling``,
``parameters``, ``band``, ``title``). This module turns such a Dataset into numbers
and figures:

* :func:`complete_designs`, :func:`summaries` (band maximum, largest force ratio,
  jumps and hysteresis inside the speed band, per design), :func:`percentile_bands`;
* :func:`exceedance_probability`, :func:`jump_probability` (binomial estimates with
  their standard errors);
* :func:`sobol_indices` (SALib, on the Saltelli sample of a ``"sobol"`` study),
  :func:`dgsm` (derivative-based bounds on the total indices, from ``gradient``),
  :func:`rank_correlations`, :func:`influential`;
* :func:`report` (JSON-serialisable numbers), :func:`figures` (matplotlib Figures);
* :func:`write_report`, the only function here that touches files: it writes the
  report, the figures and ``summary.csv`` all at once (:func:`jaxgear.output.write_all`).

Rows whose batch did not finish (``complete`` False) hold NaN and are left out of
every statistic.
"""

from __future__ import annotations

import json
import math
import os
import warnings
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from .._errors import ParameterError
from ..output import csv_bytes, figure_bytes, write_all

#: Percentiles (%) that the report and the band figure show.
PERCENTILES = (5, 50, 95)
#: Most individual designs drawn as thin grey lines in ``bands.png``.
MAX_LINES = 50
#: Names of the files :func:`write_report` writes.
REPORT_FILES = ("report.json", "summary.csv", "bands.png", "histogram.png", "scatter.png",
                "sensitivity.png")
#: Codes of the ``motion`` variable.
MOTION_CODES = {-1: "not computed", 0: "NI", 1: "SSI", 2: "DSI"}

_BRANCH_STYLE = {"up": {"color": "C0", "marker": "^"}, "down": {"color": "C3", "marker": "v"}}


# ---- reading the Dataset ------------------------------------------------------------------

def _attr_json(ds, key, default=None):
    """The attribute ``key`` of ``ds``, decoded from JSON when it is a string."""
    raw = ds.attrs.get(key)
    if raw is None:
        return default
    if isinstance(raw, (bytes, str)):
        try:
            return json.loads(raw)
        except json.JSONDecodeError as err:
            raise ParameterError(f"attrs[{key!r}] = {raw!r}: not valid JSON ({err})") from None
    return raw


def sampling(ds) -> dict:
    """The study's sampling description (attribute ``sampling``): method, samples, seed,
    calc_second_order; ``{}`` when the store has none."""
    s = _attr_json(ds, "sampling", {}) or {}
    if not isinstance(s, dict):
        raise ParameterError(f"attrs['sampling'] = {s!r}: must be a JSON object")
    return s


def parameter_specs(ds) -> dict:
    """``{name: spec}`` from the attribute ``parameters`` (dist, unit, low/high, mean/std,
    mu/sigma, levels); ``{}`` when the store has none."""
    specs = _attr_json(ds, "parameters", []) or []
    if not isinstance(specs, list):
        raise ParameterError(f"attrs['parameters'] = {specs!r}: must be a JSON list")
    return {str(s["name"]): s for s in specs if isinstance(s, dict) and "name" in s}


def _names(ds) -> list[str]:
    return [str(n) for n in np.asarray(ds["param"].values).tolist()] if "param" in ds.dims else []


def _branches(ds) -> list[str]:
    return [str(b) for b in np.asarray(ds["branch"].values).tolist()]


def _coordinate_index(ds, coordinate) -> int:
    """Position along ``coordinate`` of ``coordinate`` (an index or a name)."""
    n = ds.sizes["coordinate"]
    names = [str(c) for c in np.asarray(ds["coordinate"].values).tolist()] if "coordinate" in ds.coords else []
    if isinstance(coordinate, str):
        if coordinate not in names:
            raise ParameterError(f"coordinate = {coordinate!r}: not in the study's coordinates {names}")
        return names.index(coordinate)
    try:
        i = int(coordinate)
    except (TypeError, ValueError):
        raise ParameterError(f"coordinate = {coordinate!r}: must be an index or a name") from None
    if i != coordinate or not -n <= i < n:
        raise ParameterError(f"coordinate = {coordinate!r}: must be an index in [0, {n - 1}] or a name")
    return i % n


def _coordinate_label(ds, i) -> str:
    if "coordinate" in ds.coords:
        return str(np.asarray(ds["coordinate"].values)[i])
    return f"coordinate {i}"


def _coordinate_scale(ds, i):
    """(factor, unit) for drawing coordinate ``i``: um for a mesh deflection, mrad for a
    shaft twist (the mesh deflections come first, one per mesh)."""
    m = ds.sizes.get("mesh", 0)
    names = [str(c) for c in np.asarray(ds["mesh"].values).tolist()] if "mesh" in ds.coords else []
    label = _coordinate_label(ds, i)
    if (names and label in names) or (not names and i < m):
        return 1e6, "um"
    return 1e3, "mrad"


def complete_designs(ds) -> xr.Dataset:
    """The rows of ``ds`` whose batch finished (``complete`` True), in design order.

    Raises ParameterError when the store has no ``complete`` variable or no complete row.
    """
    if "complete" not in ds:
        raise ParameterError("the study Dataset has no 'complete' variable: not a design-study store")
    flags = np.asarray(ds["complete"].values, bool)
    keep = np.flatnonzero(flags)
    if keep.size == 0:
        raise ParameterError(f"complete: 0 of {flags.size} designs are complete; nothing to report")
    return ds.isel(design=keep)


def study_band(ds, band=None) -> tuple[float, float]:
    """The speed band of interest (rev/min): ``band``, else the attribute ``band``, else
    the whole speed grid. Raises ParameterError unless lo < hi (both finite) and the band
    holds at least one speed of the grid."""
    rpm = np.asarray(ds["rpm"].values, float)
    source = "band"
    if band is None:
        band = _attr_json(ds, "band")
        source = "attrs['band']"
    if band is None:
        return float(rpm.min()), float(rpm.max())
    try:
        lo, hi = (float(b) for b in band)
    except (TypeError, ValueError):
        raise ParameterError(f"{source} = {band!r}: must be two speeds [lo, hi] in rev/min") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ParameterError(f"{source} = [{lo:g}, {hi:g}] rev/min: must be finite")
    if not lo < hi:
        raise ParameterError(f"{source} = [{lo:g}, {hi:g}] rev/min: needs lo < hi")
    if not np.any(_in_band(rpm, (lo, hi))):
        raise ParameterError(f"{source} = [{lo:g}, {hi:g}] rev/min: holds no speed of the study's grid "
                             f"[{rpm.min():g}, {rpm.max():g}] rev/min")
    return lo, hi


def _in_band(rpm, band):
    lo, hi = band
    tol = 1e-9 * max(abs(lo), abs(hi), 1.0)
    return (rpm >= lo - tol) & (rpm <= hi + tol)


# ---- per-design summaries -----------------------------------------------------------------

def summaries(ds, *, band=None, coordinate=0, jump_rtol: float = 0.25) -> xr.Dataset:
    """Per complete design: what its sweeps do inside the speed band.

    Args:
        ds: a study Dataset (incomplete rows are dropped first, :func:`complete_designs`).
        band: (lo, hi) speed band in rev/min (default attrs ``band``, else the whole grid;
            :func:`study_band`).
        coordinate: the rms coordinate (index or name) that ``band_max``, ``jump`` and
            ``hysteresis`` use (0: the first mesh deflection).
        jump_rtol: a step between adjacent speeds, or between the two branches, is large
            when it exceeds this fraction of the larger of the two rms values.

    A jump is a change of branch, not a steep flank: a resonance flank of a linear
    response sampled every 50 rpm can rise by far more than 25 % per step. A large step
    between adjacent speeds of a branch is a jump only when

    * the motion type (``motion``: NI, SSI, DSI of any mesh) changes across the step or
      across a neighbouring one (tooth separation appears or disappears; on a coarse grid
      the separation that starts a jump is often seen one speed before the step: Fig. 2's
      up sweep separates at 7050 rpm and jumps between 7050 and 7100), or
    * the up and down sweeps coexist apart (differ by more than ``jump_rtol`` of the
      larger) at one end of the step: the step leaves or reaches a speed with two branches.

    In this model the only nonlinearity is the backlash, so coexisting branches and
    jumps need tooth separation; a store without ``motion`` has only the second test.

    Returns a Dataset over ``design`` (the complete ones, in order) with
        ``band_max``: max of rms[coordinate] over branches and the speeds in the band (m or rad);
        ``force_max``: max of ``max_force_ratio`` over branches, speeds in the band and meshes (-);
        ``jump`` (bool): some branch has a jump (above) between adjacent speeds in the band;
        ``jump_rpm`` (design, branch): the speed midway across the largest such jump
            (rev/min), NaN if none;
        ``hysteresis`` (bool): the up and down rms differ by more than ``jump_rtol`` of the
            larger at some speed in the band (False when the study has one branch only);
        ``worst_motion`` (design, mesh; when the store has ``motion``): the highest motion
            code in the band (0 NI, 1 SSI, 2 DSI, -1 not computed).
    Attributes: ``band`` [lo, hi] (rev/min), ``coordinate`` (name), ``jump_rtol``.
    """
    if not (np.isfinite(jump_rtol) and 0.0 < jump_rtol < 1.0):
        raise ParameterError(f"jump_rtol = {jump_rtol!r}: must lie in (0, 1) (a fraction of the larger rms)")
    dc = complete_designs(ds)
    lo, hi = study_band(dc, band)
    c = _coordinate_index(dc, coordinate)
    rpm = np.asarray(dc["rpm"].values, float)
    inside = np.flatnonzero(_in_band(rpm, (lo, hi)))
    branches = _branches(dc)
    full = np.asarray(dc["rms"].isel(coordinate=c).transpose("design", "branch", "rpm").values, float)
    r = full[:, :, inside]                                     # (N, B, S_band)
    n, s_all = r.shape[0], full.shape[2]
    two = "up" in branches and "down" in branches
    with np.errstate(invalid="ignore"):
        band_max = _nanmax(r.reshape(n, -1))
        f = np.asarray(dc["max_force_ratio"].transpose("design", "branch", "rpm", "mesh").values, float)
        force_max = _nanmax(f[:, :, inside, :].reshape(n, -1))
        # coexistence (N, S): the up and down sweeps apart at a speed of the grid
        coexist = np.zeros((n, s_all), bool)
        if two:
            u, d = full[:, branches.index("up")], full[:, branches.index("down")]
            coexist = np.abs(u - d) > jump_rtol * np.maximum(u, d)
        # steps between neighbouring speeds of the whole grid (N, B, S - 1), then those
        # with both speeds inside the band
        jump_rpm = np.full((n, len(branches)), np.nan)
        jump = np.zeros(n, bool)
        if s_all > 1:
            step = np.abs(np.diff(full, axis=2))
            large = step > jump_rtol * np.maximum(full[:, :, 1:], full[:, :, :-1])
            branch_change = coexist[:, None, 1:] | coexist[:, None, :-1]
            if "motion" in dc:
                mo = np.asarray(dc["motion"].transpose("design", "branch", "rpm", "mesh").values)
                changed = np.any(mo[:, :, 1:] != mo[:, :, :-1], axis=3)           # across step k
                near = changed.copy()
                near[:, :, 1:] |= changed[:, :, :-1]                              # or step k - 1
                near[:, :, :-1] |= changed[:, :, 1:]                              # or step k + 1
                branch_change = branch_change | near
            in_band = np.zeros(s_all, bool)
            in_band[inside] = True
            pair = in_band[1:] & in_band[:-1]
            counts = large & branch_change & pair[None, None, :]
            has = counts.any(axis=2)
            jump = has.any(axis=1)
            k = np.argmax(np.where(counts, step, -np.inf), axis=2)
            mid = 0.5 * (rpm[1:] + rpm[:-1])
            jump_rpm = np.where(has, mid[k], np.nan)
        hysteresis = coexist[:, inside].any(axis=1) if two else np.zeros(n, bool)
    out = xr.Dataset(
        {"band_max": ("design", band_max), "force_max": ("design", force_max),
         "jump": ("design", jump), "jump_rpm": (("design", "branch"), jump_rpm),
         "hysteresis": ("design", hysteresis)},
        coords={"design": dc["design"].values, "branch": branches},
        attrs={"band": [lo, hi], "coordinate": _coordinate_label(dc, c), "jump_rtol": float(jump_rtol)})
    if "motion" in dc:
        mo = np.asarray(dc["motion"].transpose("design", "branch", "rpm", "mesh").values)
        worst = mo[:, :, inside, :].max(axis=(1, 2)).astype(np.int8)
        out["worst_motion"] = (("design", "mesh"), worst)
        if "mesh" in dc.coords:
            out = out.assign_coords(mesh=dc["mesh"].values)
    out["band_max"].attrs["units"] = "m" if _coordinate_scale(dc, c)[1] == "um" else "rad"
    out["jump_rpm"].attrs["units"] = "rev/min"
    return out


def _nanmax(a):
    """Row-wise max ignoring NaN; NaN for an all-NaN row (no warning)."""
    finite = np.isfinite(a)
    out = np.where(finite, a, -np.inf).max(axis=1) if a.shape[1] else np.full(a.shape[0], -np.inf)
    return np.where(finite.any(axis=1), out, np.nan)


def percentile_bands(ds, percentiles=PERCENTILES, coordinate=0) -> dict:
    """Percentiles over the complete designs of rms[coordinate], at every speed.

    Returns ``{branch: {p: array over rpm}}`` (m or rad; NaN entries are ignored) and
    ``"rpm"``: the speed grid (rev/min).
    """
    p = [float(q) for q in np.atleast_1d(percentiles)]
    if not p or any(not 0.0 <= q <= 100.0 for q in p):
        raise ParameterError(f"percentiles = {percentiles!r}: each must lie in [0, 100] (%)")
    dc = complete_designs(ds)
    c = _coordinate_index(dc, coordinate)
    r = np.asarray(dc["rms"].isel(coordinate=c).transpose("design", "branch", "rpm").values, float)
    out = {"rpm": np.asarray(dc["rpm"].values, float)}
    for b, name in enumerate(_branches(dc)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)   # an all-NaN speed gives NaN
            q = np.nanpercentile(r[:, b, :], p, axis=0)
        out[name] = {pp: q[k] for k, pp in enumerate(_number(x) for x in p)}
    return out


def _number(x):
    x = float(x)
    return int(x) if x.is_integer() else x


# ---- probabilities ------------------------------------------------------------------------

def exceedance_probability(values, threshold) -> tuple[float, float]:
    """P(value > threshold) over the finite entries of ``values``, with its binomial
    standard error sqrt(p (1 - p) / n). ``threshold`` is in the unit of ``values``.
    """
    v = np.asarray(values, float).reshape(-1)
    t = float(threshold)
    if not math.isfinite(t):
        raise ParameterError(f"threshold = {threshold!r}: must be finite")
    v = v[np.isfinite(v)]
    if v.size == 0:
        raise ParameterError("values: no finite entry; the exceedance probability needs at least one")
    return _binomial(v > t)


def jump_probability(jump) -> tuple[float, float]:
    """P(a jump in the band) = mean of the ``jump`` flags (an array or a
    :func:`summaries` Dataset), with its binomial standard error."""
    flags = jump["jump"].values if isinstance(jump, xr.Dataset) else jump
    flags = np.asarray(flags, bool).reshape(-1)
    if flags.size == 0:
        raise ParameterError("jump: no design; the jump probability needs at least one")
    return _binomial(flags)


def _binomial(flags):
    n = flags.size
    p = float(np.mean(flags))
    return p, float(math.sqrt(p * (1.0 - p) / n))


# ---- sensitivities ------------------------------------------------------------------------

def _output_vector(dc, output, what="output"):
    if np.ndim(output) != 1:
        raise ParameterError(f"{what}: must be 1-D, one value per complete design; got shape {np.shape(output)}")
    y = np.asarray(output, float)
    if y.size != dc.sizes["design"]:
        raise ParameterError(f"{what}: {y.size} values, the study has {dc.sizes['design']} complete designs "
                             "(one value per complete design, in design order)")
    return y


def sobol_indices(ds, output, *, num_resamples: int = 100, conf_level: float = 0.95) -> dict:
    """First-order and total Sobol indices of ``output`` (SALib's Saltelli/Jansen
    estimators, :func:`SALib.analyze.sobol.analyze`).

    Args:
        ds: a study Dataset sampled with method ``"sobol"`` (attrs ``sampling``), every
            design complete: the estimators need the whole Saltelli sample in its order.
        output: 1-D array, one value per design in design order (e.g.
            ``summaries(ds).band_max.values``); any unit.
        num_resamples, conf_level: bootstrap of the confidence intervals (seeded from the
            study's seed, so the same store gives the same numbers).

    Returns ``{name: {"S1", "S1_conf", "ST", "ST_conf"}}`` (dimensionless; conf: half-width
    of the ``conf_level`` interval).
    """
    from SALib.analyze import sobol as salib_sobol

    s = sampling(ds)
    if s.get("method") != "sobol":
        raise ParameterError(f"sampling method = {s.get('method')!r}: Sobol indices need a study sampled with "
                             "method 'sobol' (SALib's Saltelli sample); use rank_correlations or dgsm instead")
    flags = np.asarray(ds["complete"].values, bool) if "complete" in ds else np.ones(ds.sizes["design"], bool)
    if not flags.all():
        raise ParameterError(f"complete: {int((~flags).sum())} of {flags.size} designs are not complete: Sobol "
                             "indices need the full Saltelli sample; finish the study first")
    names = _names(ds)
    p = len(names)
    second = bool(s.get("calc_second_order", False))
    per = 2 * p + 2 if second else p + 2
    y = _output_vector(ds, output)
    if y.size % per:
        raise ParameterError(f"designs = {y.size}: not a multiple of {per} (a Saltelli sample of {p} parameters"
                             f"{' with second order' if second else ''})")
    samples = s.get("samples")
    if samples is not None and int(samples) * per != y.size:
        raise ParameterError(f"sampling samples = {samples}: expected {int(samples) * per} designs, the store "
                             f"holds {y.size}")
    bad = ~np.isfinite(y)
    if bad.any():
        raise ParameterError(f"output: {int(bad.sum())} of {y.size} values are not finite (first at design "
                             f"{int(np.flatnonzero(bad)[0])}); Sobol indices need every value")
    problem = {"num_vars": p, "names": names, "bounds": [[0.0, 1.0]] * p}
    seed = s.get("seed")
    res = salib_sobol.analyze(problem, y, calc_second_order=second, num_resamples=int(num_resamples),
                              conf_level=float(conf_level), print_to_console=False,
                              seed=None if seed is None else int(seed))
    return {n: {k: float(np.asarray(res[k])[i]) for k in ("S1", "S1_conf", "ST", "ST_conf")}
            for i, n in enumerate(names)}


def dgsm(ds) -> dict:
    """Derivative-based global sensitivity measures of the study's ``objective`` Y.

    From the stored gradient dY/dx_i (``gradient``, SI units) over the complete designs:
    ``nu`` = E[(dY/dx_i)^2] (unit of (Y / x_i)^2), and ``bound``, an upper bound on the
    total Sobol index ST_i, nu_i C_i / Var(Y), with the Poincare constant C_i of the
    parameter's distribution (attrs ``parameters``):

    * uniform on [a, b]: C = (b - a)^2 / pi^2;
    * normal and truncnormal: C = std^2 (the truncated law's ``std`` parameter);
    * lognormal, levels, or a parameter the store does not describe: C = the sample
      variance of x_i, in the normal form. A lognormal law has no finite Poincare
      constant, so this ``bound`` is then an estimate, not a guaranteed bound.

    Var(Y) is the sample variance (ddof 1) of ``objective``. Returns
    ``{name: {"nu", "bound", "constant", "rule"}}``. Raises ParameterError when the store
    has no ``gradient`` or ``objective``, or Var(Y) is zero.
    """
    if "gradient" not in ds:
        raise ParameterError("gradient: the study store has none; DGSM needs d objective / d parameter "
                             "(run the study with gradients)")
    if "objective" not in ds:
        raise ParameterError("objective: the study store has a gradient but no objective")
    dc = complete_designs(ds)
    names = _names(dc)
    g = np.asarray(dc["gradient"].transpose("design", "param").values, float)
    y = np.asarray(dc["objective"].values, float)
    x = np.asarray(dc["values"].transpose("design", "param").values, float)
    ok = np.isfinite(y) & np.isfinite(g).all(axis=1)
    if ok.sum() < 2:
        raise ParameterError(f"objective/gradient: {int(ok.sum())} finite designs; DGSM needs at least 2")
    g, y, x = g[ok], y[ok], x[ok]
    var_y = float(np.var(y, ddof=1))
    if not var_y > 0:
        raise ParameterError(f"objective: variance {var_y:g}; DGSM bounds need an objective that varies")
    nu = np.mean(g * g, axis=0)
    specs = parameter_specs(dc)
    out = {}
    for i, n in enumerate(names):
        spec = specs.get(n, {})
        dist = spec.get("dist")
        if dist == "uniform" and "low" in spec and "high" in spec:
            const, rule = (float(spec["high"]) - float(spec["low"])) ** 2 / math.pi ** 2, "uniform (b-a)^2/pi^2"
        elif dist in ("normal", "truncnormal") and "std" in spec:
            const, rule = float(spec["std"]) ** 2, f"{dist} std^2"
        else:
            const = float(np.var(x[:, i], ddof=1))
            rule = f"{dist or 'undescribed'}: sample variance of x (estimate, not a guaranteed bound)"
        out[n] = {"nu": float(nu[i]), "bound": float(nu[i] * const / var_y), "constant": const, "rule": rule}
    return out


def rank_correlations(ds, output) -> dict:
    """Spearman rank correlation of ``output`` (one value per complete design, in order)
    with each parameter (:func:`scipy.stats.spearmanr`); NaN outputs are left out, and a
    parameter that does not vary gives NaN. Returns ``{name: rho}``."""
    from scipy.stats import spearmanr

    dc = complete_designs(ds)
    y = _output_vector(dc, output)
    x = np.asarray(dc["values"].transpose("design", "param").values, float)
    out = {}
    for i, n in enumerate(_names(dc)):
        ok = np.isfinite(y) & np.isfinite(x[:, i])
        if ok.sum() < 3 or np.ptp(x[ok, i]) == 0 or np.ptp(y[ok]) == 0:
            out[n] = float("nan")
            continue
        out[n] = float(spearmanr(x[ok, i], y[ok]).statistic)
    return out


def _sobol_possible(ds):
    """None when :func:`sobol_indices` can run on ``ds``, else the reason why not."""
    method = sampling(ds).get("method")
    if method != "sobol":
        return f"sampling method {method!r} is not 'sobol'"
    flags = np.asarray(ds["complete"].values, bool)
    if not flags.all():
        return f"{int((~flags).sum())} of {flags.size} designs are not complete (Sobol needs the full Saltelli sample)"
    return None


def influential(ds, output, k: int = 3, *, _sobol=None) -> dict:
    """The ``k`` parameters that most influence ``output`` (one value per complete design).

    Ranked by the total Sobol index ST when the study is a complete ``"sobol"`` sample,
    else by |Spearman rank correlation|. Returns ``{"method": "sobol ST" | "|spearman rho|",
    "names": [...], "scores": [...]}``, the largest first.
    """
    if int(k) < 1:
        raise ParameterError(f"k = {k!r}: must be at least 1")
    if _sobol is None and _sobol_possible(ds) is None:
        _sobol = sobol_indices(ds, output)
    if _sobol is not None:
        method, scores = "sobol ST", {n: v["ST"] for n, v in _sobol.items()}
    else:
        method, scores = "|spearman rho|", {n: abs(v) for n, v in rank_correlations(ds, output).items()}
    order = sorted(scores, key=lambda n: -(scores[n] if np.isfinite(scores[n]) else -np.inf))[:int(k)]
    return {"method": method, "names": order, "scores": [float(scores[n]) for n in order]}


# ---- report and figures -------------------------------------------------------------------

class _Analysis:
    """Everything the report and the figures share, computed once."""

    def __init__(self, ds, *, threshold=None, band=None, coordinate=0, jump_rtol=0.25):
        if threshold is not None:
            t = float(threshold)
            if not (math.isfinite(t) and t >= 0):
                raise ParameterError(f"threshold = {threshold!r} m: must be finite and >= 0")
        self.ds = ds
        self.dc = complete_designs(ds)
        self.threshold = None if threshold is None else float(threshold)
        self.summ = summaries(ds, band=band, coordinate=coordinate, jump_rtol=jump_rtol)
        self.coordinate = _coordinate_index(self.dc, coordinate)
        self.scale, self.unit = _coordinate_scale(self.dc, self.coordinate)
        self.names = _names(self.dc)
        self.specs = parameter_specs(ds)
        y = self.summ["band_max"].values
        self.sobol_skipped = _sobol_possible(ds)
        self.sobol = None
        if self.sobol_skipped is None:
            try:
                self.sobol = sobol_indices(ds, y)
            except ParameterError as err:
                self.sobol_skipped = str(err)
        self.dgsm = dgsm(ds) if "gradient" in ds and "objective" in ds else None
        self.rank = rank_correlations(ds, y)
        self.top = influential(ds, y, k=min(3, max(1, len(self.names))), _sobol=self.sobol) if self.names else None


def report(ds, *, threshold=None, band=None, coordinate=0, jump_rtol: float = 0.25) -> dict:
    """The numbers of a study's report, JSON-serialisable (NaN written as null).

    Args:
        ds: a study Dataset.
        threshold: band-maximum limit in m (rad for a shaft coordinate); given, the report
            holds P(band_max > threshold) with its standard error, else ``exceedance`` is None.
        band, coordinate, jump_rtol: as in :func:`summaries`.

    Keys: ``title``, ``designs`` {complete, total}, ``band_rpm`` [lo, hi] (rev/min),
    ``coordinate``, ``band_max`` {p: value} (m or rad) and ``band_max_um`` {p: value}
    (um or mrad, see ``display_unit``) at the percentiles 5/50/95, ``force_max`` {p: value},
    ``exceedance`` {threshold_m, p, standard_error, count} or None, ``jump`` and
    ``hysteresis`` {p, standard_error, count}, ``motion`` (share of designs whose worst
    motion in the band is NI/SSI/DSI, per mesh), ``rank_correlation`` {name: rho},
    ``sobol`` {output, indices} or {skipped: why}, ``dgsm`` or None, ``influential``,
    ``folds`` (with ``[analysis] folds``: designs traced and failed, P(a fold pair in the
    band) and the percentiles of the lowest and highest fold speed, rev/min) or None.
    """
    return _report(_Analysis(ds, threshold=threshold, band=band, coordinate=coordinate, jump_rtol=jump_rtol))


def _report(a: _Analysis) -> dict:
    s = a.summ
    y = s["band_max"].values
    pct = _percentiles(y)
    out = {
        "title": str(a.ds.attrs.get("title", "")),
        "designs": {"complete": int(a.dc.sizes["design"]), "total": int(a.ds.sizes["design"])},
        "sampling": sampling(a.ds),
        "band_rpm": [float(v) for v in s.attrs["band"]],
        "coordinate": s.attrs["coordinate"],
        "jump_rtol": s.attrs["jump_rtol"],
        "display_unit": a.unit,
        "band_max": pct,
        "band_max_um": {k: (None if v is None else v * a.scale) for k, v in pct.items()},
        "force_max": _percentiles(s["force_max"].values),
        "exceedance": None,
    }
    if a.threshold is not None:
        p, se = exceedance_probability(y, a.threshold)
        out["exceedance"] = {"threshold_m": a.threshold, "p": p, "standard_error": se,
                             "count": int(np.sum(y[np.isfinite(y)] > a.threshold))}
    for key in ("jump", "hysteresis"):
        p, se = jump_probability(s[key].values)
        out[key] = {"p": p, "standard_error": se, "count": int(s[key].values.sum())}
    if "worst_motion" in s:
        wm = s["worst_motion"].values
        meshes = [str(m) for m in s["mesh"].values] if "mesh" in s.coords else [str(j) for j in range(wm.shape[1])]
        out["motion"] = {m: {MOTION_CODES[c]: float(np.mean(wm[:, j] == c)) for c in MOTION_CODES}
                         for j, m in enumerate(meshes)}
    out["rank_correlation"] = a.rank
    out["sobol"] = ({"output": "band_max", "indices": a.sobol} if a.sobol is not None
                    else {"skipped": a.sobol_skipped})
    out["dgsm"] = None if a.dgsm is None else {"output": "objective", "measures": a.dgsm}
    out["influential"] = a.top
    out["folds"] = _fold_report(a) if "fold_rpm" in a.dc else None
    return _jsonable(out)


def _fold_report(a) -> dict:
    """The folds of the ripple-only periodic orbits (``[analysis] folds``): how many designs
    have a fold pair in the band, and the percentiles of the lowest and highest fold."""
    f = a.dc["fold_rpm"].values
    count = a.dc["fold_count"].values
    ok = count >= 0
    lo_band, hi_band = (float(v) for v in a.summ.attrs["band"])
    inside = np.where(np.isfinite(f), (f >= lo_band) & (f <= hi_band), False)
    pair = ok & (inside.sum(axis=1) >= 2)
    p, se = jump_probability(pair[ok]) if np.any(ok) else (float("nan"), float("nan"))
    low = np.where(ok, np.nanmin(np.where(np.isfinite(f), f, np.inf), axis=1), np.nan)
    high = np.where(ok, np.nanmax(np.where(np.isfinite(f), f, -np.inf), axis=1), np.nan)
    low[~np.isfinite(low)] = np.nan
    high[~np.isfinite(high)] = np.nan
    return {"designs_traced": int(ok.sum()), "failed": int((count == -1).sum()),
            "fold_pair_in_band": {"p": p, "standard_error": se, "count": int(pair.sum())},
            "lowest_fold_rpm": _percentiles(low), "highest_fold_rpm": _percentiles(high)}


def _percentiles(v):
    v = np.asarray(v, float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {str(p): None for p in PERCENTILES}
    return {str(p): float(q) for p, q in zip(PERCENTILES, np.percentile(v, PERCENTILES))}


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return [_jsonable(v) for v in x.tolist()]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    return x


def figures(ds, *, threshold=None, band=None, coordinate=0, jump_rtol: float = 0.25,
            max_lines: int = MAX_LINES) -> dict:
    """The report's figures, ``{file name: matplotlib Figure}``:

    * ``bands.png``: rms[coordinate] (um, or mrad for a shaft) against speed: the 5-95 %
      band shaded and the median, per branch, with up to ``max_lines`` individual designs
      as thin grey lines and the speed band of interest marked;
    * ``histogram.png``: histogram of the band maximum (um), the threshold and
      P(exceed) when ``threshold`` (m) is given;
    * ``scatter.png``: band maximum against each of the (up to 3) most influential
      parameters, designs with a jump in the band marked apart;
    * ``sensitivity.png``: S1 and ST with their confidence error bars (Sobol study), else
      |Spearman rho|; the DGSM bounds in a second panel when the store has a gradient.
    """
    return _figures(_Analysis(ds, threshold=threshold, band=band, coordinate=coordinate, jump_rtol=jump_rtol),
                    max_lines=max_lines)


def _title(a, what):
    t = str(a.ds.attrs.get("title", "")).strip()
    return f"{t}: {what}" if t else what


def _figures(a: _Analysis, max_lines=MAX_LINES) -> dict:
    return {"bands.png": _bands_figure(a, max_lines), "histogram.png": _histogram_figure(a),
            "scatter.png": _scatter_figure(a), "sensitivity.png": _sensitivity_figure(a)}


def _bands_figure(a, max_lines):
    fig = Figure(figsize=(9, 4.6), layout="constrained")
    ax = fig.subplots()
    bands = percentile_bands(a.dc, (5, 50, 95), coordinate=a.coordinate)
    rpm = bands["rpm"]
    r = np.asarray(a.dc["rms"].isel(coordinate=a.coordinate).transpose("design", "branch", "rpm").values, float)
    n = r.shape[0]
    pick = np.unique(np.linspace(0, n - 1, min(n, int(max_lines))).astype(int)) if max_lines > 0 else []
    for k, i in enumerate(pick):
        for b in range(r.shape[1]):
            ax.plot(rpm, r[i, b] * a.scale, color="0.75", lw=0.4, zorder=1,
                    label=f"{len(pick)} individual designs" if k == 0 and b == 0 else "_nolegend_")
    for name in _branches(a.dc):
        st = _BRANCH_STYLE.get(name, {"color": "C2", "marker": "o"})
        q = bands[name]
        ax.fill_between(rpm, q[5] * a.scale, q[95] * a.scale, color=st["color"], alpha=0.22, lw=0, zorder=2,
                        label=f"{name}: 5-95 %")
        ax.plot(rpm, q[50] * a.scale, color=st["color"], lw=1.4, ls="-" if name != "down" else "--", zorder=3,
                label=f"{name}: median")
    lo, hi = a.summ.attrs["band"]
    if lo > rpm.min() or hi < rpm.max():
        ax.axvspan(lo, hi, color="0.5", alpha=0.07, lw=0, label="speed band")
    lab = a.summ.attrs["coordinate"]
    ax.set_xlabel("input speed (rev/min)")
    ax.set_ylabel(f"{lab} rms ({a.unit})")
    ax.set_title(_title(a, f"rms {lab} ({a.unit}) over {n} designs: median and 5-95 % band"), fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, frameon=False, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig


def _histogram_figure(a):
    fig = Figure(figsize=(7, 4.2), layout="constrained")
    ax = fig.subplots()
    y = a.summ["band_max"].values * a.scale
    y = y[np.isfinite(y)]
    bins = int(np.clip(np.sqrt(max(y.size, 1)), 5, 60))
    if y.size:
        ax.hist(y, bins=bins, color="C0", alpha=0.75, edgecolor="white", lw=0.5)
    lo, hi = a.summ.attrs["band"]
    if a.threshold is not None:
        p, se = exceedance_probability(a.summ["band_max"].values, a.threshold)
        t = a.threshold * a.scale
        ax.axvline(t, color="C3", ls="--", lw=1.2,
                   label=f"threshold {t:.4g} {a.unit}\nP(band max > threshold) = {p:.3f} +/- {se:.3f}")
        ax.legend(fontsize=8, loc="best", framealpha=0.9)
    lab = a.summ.attrs["coordinate"]
    ax.set_xlabel(f"max rms {lab} in {lo:g}-{hi:g} rev/min ({a.unit})")
    ax.set_ylabel("designs")
    ax.set_title(_title(a, f"band maximum of rms {lab} ({a.unit}), {y.size} designs"), fontsize=10)
    ax.grid(alpha=0.3)
    return fig


def _scatter_figure(a):
    names = a.top["names"] if a.top else []
    k = max(1, len(names))
    fig = Figure(figsize=(4.2 * k, 3.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, k, sharey=True, squeeze=False)[0])
    y = a.summ["band_max"].values * a.scale
    jump = a.summ["jump"].values
    x_all = np.asarray(a.dc["values"].transpose("design", "param").values, float)
    lab = a.summ.attrs["coordinate"]
    for ax, name, score in zip(axes, names, a.top["scores"] if a.top else []):
        x = x_all[:, a.names.index(name)]
        ax.scatter(x[~jump], y[~jump], s=9, color="C0", marker="o", alpha=0.6, lw=0, label="no jump in band")
        if jump.any():
            ax.scatter(x[jump], y[jump], s=16, color="C3", marker="x", lw=0.9, label="jump in band")
        unit = str(a.specs.get(name, {}).get("unit", "") or "")
        ax.set_xlabel(f"{name}" + (f" ({unit})" if unit else ""))
        ax.set_title(f"{name}: {a.top['method']} = {score:.3g}", fontsize=9)
        ax.grid(alpha=0.3)
    if not names:
        axes[0].text(0.5, 0.5, "no parameters", ha="center", va="center", transform=axes[0].transAxes)
    axes[0].set_ylabel(f"band max rms {lab} ({a.unit})")
    axes[0].legend(fontsize=7, frameon=False)
    fig.suptitle(_title(a, f"band maximum of rms {lab} ({a.unit}) against the most influential parameters"),
                 fontsize=10)
    return fig


def _sensitivity_figure(a):
    panels = 2 if a.dgsm is not None else 1
    fig = Figure(figsize=(max(6.0, 0.9 * len(a.names) + 3) * (1 if panels == 1 else 1.6), 4.2),
                 layout="constrained")
    axes = fig.subplots(1, panels, squeeze=False)[0]
    x = np.arange(len(a.names))
    ax = axes[0]
    if a.sobol is not None:
        w = 0.38
        s1 = [a.sobol[n]["S1"] for n in a.names]
        st = [a.sobol[n]["ST"] for n in a.names]
        ax.bar(x - w / 2, s1, w, yerr=[a.sobol[n]["S1_conf"] for n in a.names], capsize=3, color="C0",
               label="S1 (first order)")
        ax.bar(x + w / 2, st, w, yerr=[a.sobol[n]["ST_conf"] for n in a.names], capsize=3, color="C1",
               label="ST (total)")
        ax.set_ylabel("Sobol index (-)")
        ax.set_title("Sobol indices of the band maximum (-), 95 % intervals", fontsize=9)
        ax.legend(fontsize=7, frameon=False)
    else:
        rho = [abs(a.rank[n]) if np.isfinite(a.rank[n]) else 0.0 for n in a.names]
        ax.bar(x, rho, 0.6, color="C0")
        ax.set_ylim(0, 1)
        ax.set_ylabel("|Spearman rho| (-)")
        ax.set_title("|rank correlation| of the band maximum with each parameter (-)", fontsize=9)
    if a.dgsm is not None:
        b = axes[1]
        b.bar(x, [a.dgsm[n]["bound"] for n in a.names], 0.6, color="C2")
        b.set_ylabel("DGSM bound on ST (-)")
        b.set_title("DGSM upper bound on ST of the objective (-)", fontsize=9)
    for axx in axes:
        axx.set_xticks(x, a.names, rotation=30, ha="right", fontsize=8)
        axx.grid(alpha=0.3, axis="y")
    fig.suptitle(_title(a, "sensitivity"), fontsize=10)
    return fig


# ---- files --------------------------------------------------------------------------------

def summary_columns(a_or_ds, **kw) -> dict:
    """Columns of ``summary.csv``: one row per complete design: ``design`` (its index),
    one column per parameter (SI units), ``band_max_um`` (um, or mrad for a shaft),
    ``force_max`` (-), ``jump`` (0/1)."""
    a = a_or_ds if isinstance(a_or_ds, _Analysis) else _Analysis(a_or_ds, **kw)
    x = np.asarray(a.dc["values"].transpose("design", "param").values, float)
    design = np.asarray(a.dc["design"].values)
    if design.dtype.kind not in "iuf":
        design = np.flatnonzero(np.asarray(a.ds["complete"].values, bool))
    cols = {"design": design}
    for i, n in enumerate(a.names):
        if n in ("design", "band_max_um", "force_max", "jump"):
            n = f"param_{n}"
        cols[n] = x[:, i]
    cols["band_max_um"] = a.summ["band_max"].values * a.scale
    cols["force_max"] = a.summ["force_max"].values
    cols["jump"] = a.summ["jump"].values.astype(int)
    return cols


def _check_out_dir(path) -> None:
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ParameterError(f"out_dir = {str(path)!r}: exists and is not a directory")
    q = p
    while not q.exists() and q.parent != q:
        q = q.parent
    if q.exists() and not q.is_dir():
        raise ParameterError(f"out_dir = {str(path)!r}: {q} is a file, so the directory cannot be made")
    if q.exists() and not os.access(q, os.W_OK | os.X_OK):
        raise ParameterError(f"out_dir = {str(path)!r}: {q} is not writable")


def write_report(store_or_ds, out_dir, **kw) -> list[str]:
    """Write a study's report into ``out_dir``; returns the written paths.

    ``store_or_ds``: a Zarr store path (opened with :func:`xarray.open_zarr`) or a
    Dataset. ``kw``: ``threshold`` (m), ``band`` (rev/min), ``coordinate``, ``jump_rtol``
    (see :func:`report`), ``max_lines`` (see :func:`figures`). Files: ``report.json``,
    ``summary.csv`` (:func:`summary_columns`), ``bands.png``, ``histogram.png``,
    ``scatter.png``, ``sensitivity.png``; all are built first and written by one call of
    :func:`jaxgear.output.write_all`, so a failure writes nothing. A bad ``out_dir``
    (a file, or under one; not writable) raises ParameterError before any work.
    """
    _check_out_dir(out_dir)
    max_lines = kw.pop("max_lines", MAX_LINES)
    unknown = set(kw) - {"threshold", "band", "coordinate", "jump_rtol"}
    if unknown:
        raise ParameterError(f"write_report: unknown option(s) {sorted(unknown)}")
    if isinstance(store_or_ds, xr.Dataset):
        ds = store_or_ds
    else:
        path = Path(store_or_ds)
        if not path.exists():
            raise ParameterError(f"store = {str(store_or_ds)!r}: no such Zarr store")
        try:
            ds = xr.open_zarr(path)
        except Exception as err:  # noqa: BLE001 - any reader failure is a bad store
            raise ParameterError(f"store = {str(store_or_ds)!r}: cannot be opened as a Zarr store ({err})") from None
    ds = ds.load()              # the statistics read every variable: read the store once
    a = _Analysis(ds, **kw)
    rep = _report(a)
    files = {"report.json": (json.dumps(rep, indent=2, allow_nan=False) + "\n").encode(),
             "summary.csv": csv_bytes(summary_columns(a))}
    for name, fig in _figures(a, max_lines=max_lines).items():
        files[name] = figure_bytes(fig)
    return write_all(out_dir, files)
