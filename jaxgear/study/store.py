"""The study store: an xarray Dataset in a Zarr store, written batch by batch.

Layout (``docs/study.md``): dimensions ``design``, ``branch`` ("up", "down"), ``rpm``
(rev/min), ``coordinate`` (mesh deflections, m; then shaft twists, rad), ``mesh`` and
``param``; the sampled values as the variable ``values`` (design, param) and as one
coordinate along ``design`` per parameter; the metrics of
:func:`jaxgear.study.batch.sweep_batch`; ``complete`` (design), True once the design's
batch is written. The spec, its fingerprint, the jaxgear version, the model and the
windows are in the attributes.

Consistency: the store is created whole (metadata, the designs, every metric filled
with NaN or -1) in a temporary folder beside the target and renamed into place; each
batch then writes its rows (one Zarr chunk per batch along ``design``, so batches share
no chunk) and only after them its ``complete`` flags: the flags are the batch's commit
record, and a design counts (in the report, in a resume) only when its flag is set. A
batch killed half-way leaves its flags False, its rows NaN or holding what was written
before the kill, and :func:`completed_batches` hands it back to be computed again. Zarr format 2 with
consolidated metadata, which ``xarray.open_zarr`` reads without jaxgear.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import warnings
from pathlib import Path

import numpy as np

from .._errors import ParameterError

ZARR_FORMAT = 2

#: Metric -> (trailing dimension, unit, meaning, fill value, dtype).
METRICS = {
    "rms": ("coordinate", "m or rad", "rms about the mean of each coordinate", np.nan, "f8"),
    "p2p": ("coordinate", "m or rad", "peak-to-peak of each coordinate", np.nan, "f8"),
    "max_force_ratio": ("mesh", "-", "max |F_j| / Fbar_j over the window", np.nan, "f8"),
    "separated_fraction": ("mesh", "-", "fraction of the window off the drive flank", np.nan, "f8"),
    "force_rms": ("mesh", "N", "rms about the mean of the mesh force", np.nan, "f8"),
    "motion": ("mesh", "-", "0 NI, 1 SSI, 2 DSI; -1 not computed", -1, "i1"),
}


def _xr():
    try:
        import xarray as xr  # lazy: xarray (the study extra)
    except ImportError:                                  # pragma: no cover - the extra
        raise ParameterError('design studies need xarray and zarr: pip install "jaxgear[study]"') from None
    return xr


def _row_unit(name: str, mesh_names) -> str:
    """The unit of a coordinate row: a mesh's deflection m, a bearing's force (a coupled
    train's ``bearing.B.x``) N, a shaft's twist rad."""
    if name in mesh_names:
        return "m"
    return "N" if name.startswith("bearing.") else "rad"


def template(spec, values, coordinate_names, mesh_names, attrs: dict):
    """The whole store as an xarray Dataset, every metric at its fill value."""
    xr = _xr()
    n, s = values.shape[0], spec.rpm.size
    nb = len(spec.directions)
    dims = {"coordinate": len(coordinate_names), "mesh": len(mesh_names)}
    data = {}
    for name, (last, unit, meaning, fill, dtype) in METRICS.items():
        if last == "coordinate" and any(c.startswith("bearing.") for c in coordinate_names):
            unit = "m or N (coordinate_unit)"             # a coupled train: bearing force rows
        data[name] = (("design", "branch", "rpm", last), np.full((n, nb, s, dims[last]), fill, dtype),
                      {"units": unit, "long_name": meaning})
    data["values"] = (("design", "param"), np.asarray(values, float),
                      {"long_name": "sampled parameter values (SI units, param's unit attribute)"})
    data["complete"] = (("design",), np.zeros(n, bool), {"long_name": "the design's batch is written"})
    if spec.objective is not None:
        data["objective"] = (("design",), np.full(n, np.nan), {"long_name": spec.objective["kind"]})
        data["gradient"] = (("design", "param"), np.full((n, len(spec.names)), np.nan),
                            {"long_name": "d objective / d parameter (SI units)"})
    if spec.folds:
        data["fold_rpm"] = (("design", "fold"), np.full((n, spec.folds), np.nan),
                            {"units": "rev/min", "long_name": "fold speeds of the ripple-only periodic"
                                                              " orbits over the band, ascending"})
        data["fold_count"] = (("design",), np.full(n, -2, "i2"),
                              {"long_name": "folds found (-1: the continuation failed, -2: not computed)"})
    coords = {"design": np.arange(n), "branch": list(spec.directions),
              "rpm": ("rpm", np.asarray(spec.rpm, float), {"units": "rev/min"}),
              "coordinate": list(coordinate_names), "mesh": list(mesh_names),
              "coordinate_unit": ("coordinate", [_row_unit(c, mesh_names) for c in coordinate_names]),
              "param": list(spec.names),
              "unit": ("param", [v.unit for v in spec.variables])}
    for i, v in enumerate(spec.variables):
        coords[v.name] = ("design", np.asarray(values[:, i], float), {"units": v.unit})
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _encoding(ds, batch):
    enc = {}
    for name, var in ds.data_vars.items():
        chunks = tuple(batch if d == "design" else ds.sizes[d] for d in var.dims)
        enc[name] = {"chunks": chunks}
    return enc


def create(path, ds, batch: int) -> None:
    """Write ``ds`` as a new store at ``path``, whole or not at all."""
    path = Path(path)
    if path.exists():
        raise ParameterError(f"--out {path}: exists; continue it with --resume, or give a new path")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.jaxgear-", dir=path.parent))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ds.to_zarr(tmp / "store.zarr", mode="w", encoding=_encoding(ds, batch),
                       zarr_format=ZARR_FORMAT, consolidated=True)
        os.rename(tmp / "store.zarr", path)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def open_store(path):
    """The store at ``path`` as a lazy xarray Dataset."""
    xr = _xr()
    path = Path(path)
    if not path.exists():
        raise ParameterError(f"store {path}: no such store")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return xr.open_zarr(path, consolidated=True, zarr_format=ZARR_FORMAT)
    except Exception as err:               # not a Zarr store, or not one of ours
        raise ParameterError(f"store {path}: cannot be read as a Zarr store ({type(err).__name__}: {err})") from None


def completed_batches(path, n_designs: int, batch: int) -> np.ndarray:
    """Which batches are complete (bool per batch), read chunk by chunk so that one
    damaged flag chunk counts as an incomplete batch instead of failing the read."""
    import zarr  # lazy: zarr (the study extra)

    arr = zarr.open_array(str(Path(path) / "complete"), mode="r", zarr_format=ZARR_FORMAT)
    n_batches = -(-n_designs // batch)
    done = np.zeros(n_batches, bool)
    for k in range(n_batches):
        try:
            done[k] = bool(np.all(arr[k * batch:min(n_designs, (k + 1) * batch)]))
        except Exception:                  # a flag chunk cut short by a kill
            done[k] = False
    return done


def check_same_study(path, attrs: dict) -> None:
    """Refuse a store made by another spec (its fingerprint differs)."""
    ds = open_store(path)
    theirs = ds.attrs.get("spec_fingerprint")
    if theirs is None:
        raise ParameterError(f"store {path}: not a jaxgear study store (no spec_fingerprint attribute)")
    if theirs != attrs["spec_fingerprint"]:
        old = json.loads(ds.attrs.get("spec", "{}"))
        new = json.loads(attrs["spec"])
        diff = sorted(f"[{sec}] {k}" for sec in set(old) | set(new)
                      for k in set(old.get(sec, {})) | set(new.get(sec, {}))
                      if old.get(sec, {}).get(k) != new.get(sec, {}).get(k))
        said = f" (changed: {', '.join(diff[:6])})" if diff else " (the base train differs)"
        raise ParameterError(f"store {path}: made by another spec{said}; --resume continues only the"
                             " same study: give a new --out for this one")


def write_batch(path, start: int, out: dict, objective=None, gradient=None, folds=None) -> None:
    """Write one batch's rows from ``start``, then its ``complete`` flags."""
    xr = _xr()
    b = next(iter(out.values())).shape[0]
    region = {"design": slice(start, start + b)}
    data = {}
    for name, (last, *_rest) in METRICS.items():
        data[name] = (("design", "branch", "rpm", last), np.asarray(out[name]).astype(METRICS[name][4]))
    if objective is not None:
        data["objective"] = (("design",), np.asarray(objective, float))
        data["gradient"] = (("design", "param"), np.asarray(gradient, float))
    if folds is not None:
        data["fold_rpm"] = (("design", "fold"), np.asarray(folds[0], float))
        data["fold_count"] = (("design",), np.asarray(folds[1], "i2"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        xr.Dataset(data).to_zarr(path, region=region, zarr_format=ZARR_FORMAT)
        xr.Dataset({"complete": (("design",), np.ones(b, bool))}).to_zarr(path, region=region,
                                                                          zarr_format=ZARR_FORMAT)
