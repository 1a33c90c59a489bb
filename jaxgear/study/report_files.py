"""The files of a design study's report: ``report.json``, ``summary.csv`` and the figures,
written all at once (:func:`write_report`)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import xarray as xr

from .._errors import ParameterError
from ..io.files import check_out_dir
from ..output import csv_bytes, figure_bytes, write_all
from .analysed import AnalysedStudy
from .numbers import report_of
from .report_figures import MAX_LINES, figures_of

#: Names of the files :func:`write_report` writes.
REPORT_FILES = ("report.json", "summary.csv", "bands.png", "histogram.png", "scatter.png",
                "sensitivity.png")


def summary_columns(a_or_ds, **kw) -> dict:
    """Columns of ``summary.csv``: one row per complete design: ``design`` (its index),
    one column per parameter (SI units), ``band_max_um`` (um, or mrad for a shaft),
    ``force_max`` (-), ``jump`` (0/1)."""
    a = a_or_ds if isinstance(a_or_ds, AnalysedStudy) else AnalysedStudy(a_or_ds, **kw)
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
    """The one ``--out`` check (:func:`jaxgear.io.files.check_out_dir`), naming ``out_dir``."""
    if path is None:
        raise ParameterError("out_dir = None: give the folder for the report")
    check_out_dir(path, f"out_dir = {str(path)!r}")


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
    a = AnalysedStudy(ds, **kw)
    rep = report_of(a)
    files = {"report.json": (json.dumps(rep, indent=2, allow_nan=False) + "\n").encode(),
             "summary.csv": csv_bytes(summary_columns(a))}
    for name, fig in figures_of(a, max_lines=max_lines).items():
        files[name] = figure_bytes(fig)
    return write_all(out_dir, files)
