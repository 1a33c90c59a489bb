"""The numbers of a design study's report: one JSON-serialisable dict (:func:`report`)."""

from __future__ import annotations

import math

import numpy as np

from .analysed import AnalysedStudy
from .dataset import sampling
from .probability import exceedance_probability, jump_probability
from .summaries import PERCENTILES

#: Codes of the ``motion`` variable.
MOTION_CODES = {-1: "not computed", 0: "NI", 1: "SSI", 2: "DSI"}


def report(ds, *, threshold=None, band=None, coordinate=0, jump_rtol: float = 0.25) -> dict:
    """The numbers of a study's report, JSON-serialisable (NaN written as null).

    Args:
        ds: a study Dataset.
        threshold: band-maximum limit in m (rad for a shaft coordinate); given, the report
            holds P(band_max > threshold) with its standard error, else ``exceedance`` is None.
        band, coordinate, jump_rtol: as in :func:`jaxgear.study.summaries.summaries`.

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
    return report_of(AnalysedStudy(ds, threshold=threshold, band=band, coordinate=coordinate, jump_rtol=jump_rtol))


def report_of(a: AnalysedStudy) -> dict:
    """:func:`report` of a Dataset already analysed (:class:`AnalysedStudy`)."""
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
