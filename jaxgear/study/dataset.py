"""Reading a design study's Dataset: its attributes, names, coordinates, complete rows and speed band.

A design study (:mod:`jaxgear.study`) sweeps many sampled designs of one drivetrain up
and down over one speed grid and stores the results as an :class:`xarray.Dataset`
(dimensions ``design``, ``branch`` ("up", "down"), ``rpm`` (rev/min), ``coordinate``,
``mesh``, ``param``; variables ``rms``, ``p2p`` (m or rad), ``max_force_ratio``,
``separated_fraction``, ``motion``, ``force_rms`` (N), ``values`` (SI units),
``complete``; optional ``objective`` and ``gradient``; JSON attributes ``sampling``,
``parameters``, ``band``, ``title``). The functions here read it: the JSON attributes
(:func:`sampling`, :func:`parameter_specs`), the names along its dimensions, a
coordinate by index or name and its display unit, the rows whose batch finished
(:func:`complete_designs`) and the speed band of interest (:func:`study_band`).
"""

from __future__ import annotations

import json
import math

import numpy as np
import xarray as xr

from .._errors import ParameterError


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


def param_names(ds) -> list[str]:
    """The names of the study's parameters (dimension ``param``; [] when it has none)."""
    return [str(n) for n in np.asarray(ds["param"].values).tolist()] if "param" in ds.dims else []


def branch_names(ds) -> list[str]:
    """The study's branches (dimension ``branch``: "up", "down")."""
    return [str(b) for b in np.asarray(ds["branch"].values).tolist()]


def coordinate_index(ds, coordinate) -> int:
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


def coordinate_label(ds, i) -> str:
    """The name of coordinate ``i`` (``coordinate i`` when the store names none)."""
    if "coordinate" in ds.coords:
        return str(np.asarray(ds["coordinate"].values)[i])
    return f"coordinate {i}"


def coordinate_scale(ds, i):
    """(factor, unit) for drawing coordinate ``i``: um for a mesh deflection, mrad for a
    shaft twist (the mesh deflections come first, one per mesh)."""
    m = ds.sizes.get("mesh", 0)
    names = [str(c) for c in np.asarray(ds["mesh"].values).tolist()] if "mesh" in ds.coords else []
    label = coordinate_label(ds, i)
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
    if not np.any(in_band(rpm, (lo, hi))):
        raise ParameterError(f"{source} = [{lo:g}, {hi:g}] rev/min: holds no speed of the study's grid "
                             f"[{rpm.min():g}, {rpm.max():g}] rev/min")
    return lo, hi


def in_band(rpm, band):
    """Which speeds of ``rpm`` (rev/min) lie in ``band`` = (lo, hi), ends included (to 1e-9 relative)."""
    lo, hi = band
    tol = 1e-9 * max(abs(lo), abs(hi), 1.0)
    return (rpm >= lo - tol) & (rpm <= hi + tol)
