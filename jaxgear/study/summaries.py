"""Per-design summaries of a design study: what each design's sweeps do inside the speed band,
and the percentile bands of the rms over the designs at every speed."""

from __future__ import annotations

import warnings

import numpy as np
import xarray as xr

from .._errors import ParameterError
from .dataset import (branch_names, complete_designs, coordinate_index, coordinate_label, coordinate_scale, in_band,
                      study_band)

#: Percentiles (%) that the report and the band figure show.
PERCENTILES = (5, 50, 95)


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
    c = coordinate_index(dc, coordinate)
    rpm = np.asarray(dc["rpm"].values, float)
    inside = np.flatnonzero(in_band(rpm, (lo, hi)))
    branches = branch_names(dc)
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
            band_mask = np.zeros(s_all, bool)
            band_mask[inside] = True
            pair = band_mask[1:] & band_mask[:-1]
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
        attrs={"band": [lo, hi], "coordinate": coordinate_label(dc, c), "jump_rtol": float(jump_rtol)})
    if "motion" in dc:
        mo = np.asarray(dc["motion"].transpose("design", "branch", "rpm", "mesh").values)
        worst = mo[:, :, inside, :].max(axis=(1, 2)).astype(np.int8)
        out["worst_motion"] = (("design", "mesh"), worst)
        if "mesh" in dc.coords:
            out = out.assign_coords(mesh=dc["mesh"].values)
    out["band_max"].attrs["units"] = "m" if coordinate_scale(dc, c)[1] == "um" else "rad"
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
    c = coordinate_index(dc, coordinate)
    r = np.asarray(dc["rms"].isel(coordinate=c).transpose("design", "branch", "rpm").values, float)
    out = {"rpm": np.asarray(dc["rpm"].values, float)}
    for b, name in enumerate(branch_names(dc)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)   # an all-NaN speed gives NaN
            q = np.nanpercentile(r[:, b, :], p, axis=0)
        out[name] = {pp: q[k] for k, pp in enumerate(_number(x) for x in p)}
    return out


def _number(x):
    x = float(x)
    return int(x) if x.is_integer() else x
