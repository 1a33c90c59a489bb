"""Global sensitivities of a design study's output to its parameters: Sobol indices (SALib),
derivative-based bounds (DGSM) from the stored gradient, Spearman rank correlations, and
the most influential parameters."""

from __future__ import annotations

import math

import numpy as np

from .._errors import ParameterError
from .dataset import complete_designs, param_names, parameter_specs, sampling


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
    from SALib.analyze import sobol as salib_sobol  # lazy: SALib (the study extra)

    s = sampling(ds)
    if s.get("method") != "sobol":
        raise ParameterError(f"sampling method = {s.get('method')!r}: Sobol indices need a study sampled with "
                             "method 'sobol' (SALib's Saltelli sample); use rank_correlations or dgsm instead")
    flags = np.asarray(ds["complete"].values, bool) if "complete" in ds else np.ones(ds.sizes["design"], bool)
    if not flags.all():
        raise ParameterError(f"complete: {int((~flags).sum())} of {flags.size} designs are not complete: Sobol "
                             "indices need the full Saltelli sample; finish the study first")
    names = param_names(ds)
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
    names = param_names(dc)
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
    from scipy.stats import spearmanr  # lazy: scipy (the study extra)

    dc = complete_designs(ds)
    y = _output_vector(dc, output)
    x = np.asarray(dc["values"].transpose("design", "param").values, float)
    out = {}
    for i, n in enumerate(param_names(dc)):
        ok = np.isfinite(y) & np.isfinite(x[:, i])
        if ok.sum() < 3 or np.ptp(x[ok, i]) == 0 or np.ptp(y[ok]) == 0:
            out[n] = float("nan")
            continue
        out[n] = float(spearmanr(x[ok, i], y[ok]).statistic)
    return out


def sobol_possible(ds):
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
    if _sobol is None and sobol_possible(ds) is None:
        _sobol = sobol_indices(ds, output)
    if _sobol is not None:
        method, scores = "sobol ST", {n: v["ST"] for n, v in _sobol.items()}
    else:
        method, scores = "|spearman rho|", {n: abs(v) for n, v in rank_correlations(ds, output).items()}
    order = sorted(scores, key=lambda n: -(scores[n] if np.isfinite(scores[n]) else -np.inf))[:int(k)]
    return {"method": method, "names": order, "scores": [float(scores[n]) for n in order]}
