"""What ``jaxgear orbits`` reports: the JSON payload (per branch: speeds, rms in um, Floquet
multipliers; the bifurcations; fold gradients and the fold curve), the summary lines,
the columns of ``branch.csv`` and the files of ``--out`` (SI in, um and rpm out as the keys
say).
"""

from __future__ import annotations

import json
import math

import numpy as np

from ..io.output import csv_bytes, figure_bytes
from ..model.graph import as_train
from .common import backlash_label, train_label

#: --excitation choices (:func:`jaxgear.analysis.periodic.excitation_only`).
EXCITATION_CHOICES = ("all", "ripple", "mesh")
EXCITATION_TEXT = {"all": "every excitation (motor ripple and the mesh tables)",
                   "ripple": "motor ripple only (mesh TE harmonics off)",
                   "mesh": "mesh excitations only (ripple off)"}


def _num(x):
    """A JSON number: a float, or None where not finite."""
    v = float(x)
    return v if math.isfinite(v) else None



def _force_rows(names) -> list[int]:
    """The rows of a coupled train's bearing forces (N), ``bearing.NAME.x`` ...: not in um."""
    return [j for j, n in enumerate(names) if str(n).startswith("bearing.")]


def _um_rows(rms, names):
    """rms (points, rows) of the deflections and twists in um (urad), the bearing rows left out."""
    drop = set(_force_rows(names))
    keep = [j for j in range(np.shape(rms)[-1]) if j not in drop]
    return np.asarray(rms)[..., keep] * 1e6


def _branch_payload(branch, key, label) -> dict:
    mu = np.asarray(branch.multipliers)
    names = list(branch.names)
    d = {"label": label, "end": branch.end, key: [float(v) for v in branch.values],
         "rms_um": _um_rows(branch.rms, names).tolist(),
         "stable": [bool(s) for s in branch.stable],
         "multipliers": np.stack([mu.real, mu.imag], axis=-1).tolist()}
    rows = _force_rows(names)
    if rows:                   # a coupled train: {bearing: [x, y, z] per point}, N (as the sweep's)
        f = np.asarray(branch.rms)[:, rows].reshape(len(branch.values), -1, 3)
        bearings = [names[j].split(".")[1] for j in rows[::3]]
        d["bearing_force_rms_n"] = {b: f[:, i, :].T.tolist() for i, b in enumerate(bearings)}
    return d


def orbits_payload(response, key, gradients, curve, timing) -> dict:
    """The ``--json`` structure (see the command's description)."""
    branches = [_branch_payload(br, key, lab) for br, lab in zip(response.branches, response.labels)]
    d = {"branch": branches[0], "branches": branches,
         "bifurcations": [{"type": b.kind, key: float(b.value), "branch": lab,
                           "rms_um": _um_rows(b.rms, response.branches[0].names).tolist(),
                           **({"mesh": b.mesh, "flank": b.flank, "extreme": b.extreme} if b.kind == "grazing" else {})}
                          for lab, b in response.bifurcations()],
         "notes": list(response.notes)}
    if gradients is not None:
        d["fold_gradient"] = [{key: float(f.value), "gradient": {k: _num(v) for k, v in g.items()}}
                              for f, g in gradients]
    if curve is not None:
        folds = np.asarray(curve.folds, float).reshape(len(curve.values), -1)
        d["fold_curve"] = {"parameter": curve.name, "values": [float(v) for v in curve.values],
                           "folds_rpm": [[_num(x) for x in row] for row in folds],
                           "cusp": _num(curve.cusp) if curve.cusp is not None else None}
    d["timing_s"] = {"total": round(float(timing["total"]), 4), "compile": round(float(timing["compile"]), 4)}
    return d


def _what(args, system, model, problem):
    ripple = float(np.ravel(np.asarray(system.motor.effective_ripple))[0])
    ze = float(np.asarray(system.motor.ze))
    if args.method == "shooting":
        raised = (f", raised for the highest mode at {problem.rpm_min:g} rpm as the sweeps"
                  if problem.rpm_min is not None else "")
        how = (f"shooting ({problem.segments} segments, {problem.steps} RK4 steps per period of"
               f" {problem.revs:.4g} rev{raised})")
    else:
        how = f"harmonic balance ({len(problem.harmonics)} harmonics, period {problem.revs:.4g} rev)"
    return (f"{how}, {model.name} model, {backlash_label(model)}, {train_label(args, system)},"
            f" excitation: {EXCITATION_TEXT[args.excitation]}, That = {ripple:g}, Ze = {ze:g}")


def summary_lines(args, system, model, response, key, start, stop, gradients, curve, timing, problem):
    """The short human summary: each branch, its folds and limits with their values, timing."""
    unit = " rpm" if key == "rpm" else ""
    lines = [f"orbits: {_what(args, system, model, problem)}:"]
    first_name = "q1"
    count = 0
    for br, lab in zip(response.branches, response.labels):
        values = np.asarray(br.values)
        stable = np.asarray(br.stable, bool)
        names = list(br.names)
        first_name = names[0] if names else "q1"
        ends = (f"ends at a limit (a canard-like family, docs/model.md 10) at {br.bifurcations[-1].value:.7g}{unit}"
                if br.end == "limit" else "leaves the band between the limits" if lab.startswith("middle")
                else "leaves the range")
        lines.append(f"  branch {lab}: {values.size} points, {int(stable.sum())} stable, {int((~stable).sum())}"
                     f" unstable, spanning {values.min():.6g}-{values.max():.6g}{unit}; {ends}")
        for b in br.bifurcations:
            if b.kind == "fold":
                count += 1
                lines.append(f"    fold {count} at {b.value:.6g}{unit} ({first_name} rms"
                             f" {float(np.asarray(b.rms)[0]) * 1e6:.4g} um)")
            elif b.kind == "grazing":
                lines.append(f"    grazing of {b.mesh}'s {b.flank} flank ({'lowest' if b.extreme == 'min' else 'highest'}"
                             f" q - e on the boundary) at {b.value:.6g}{unit}")
            elif b.kind != "limit":
                lines.append(f"    {b.kind} at {b.value:.6g}{unit} ({first_name} rms"
                             f" {float(np.asarray(b.rms)[0]) * 1e6:.4g} um)")
    if not count:
        lines.append("  no fold on the branches")
    for note in response.notes:
        lines.append(f"  note: {note}")
    if gradients is not None:
        per = "rpm" if key == "rpm" else key
        lines.append(f"  fold gradients (d fold {per} / d parameter, {per} per SI unit):")
        if not gradients:
            lines.append("    (no fold)")
        for i, (f, g) in enumerate(gradients):
            lines.append(f"    fold {i + 1} at {f.value:.6g}{unit}: "
                         + ", ".join(f"{k} {v:.4g}" for k, v in g.items()))
    if curve is not None:
        vals = np.asarray(curve.values)
        cusp = curve.cusp
        where = (f"cusp at {curve.name} = {cusp:.6g}" if cusp is not None and np.isfinite(cusp)
                 else "no cusp found in the range")
        nf = np.asarray(curve.folds).reshape(vals.size, -1).shape[1]
        lines.append(f"  fold curve over {curve.name} {vals[0]:g}-{vals[-1]:g} ({vals.size} values,"
                     f" {nf} folds): {where}")
    lines.append(f"  time {timing['total']:.2f} s (compile {timing['compile']:.2f} s)")
    return lines


def branch_columns(response, key, n_mesh) -> dict:
    """branch.csv: branch number (from 1, in the order traced), parameter value, rms of every
    coordinate (um; shaft twists urad; a coupled train's bearing forces ``rms_F_NAME_x_n``,
    N), stable, |mu|max."""
    branches = response.branches
    cols = {"branch": np.concatenate([np.full(len(br.values), k + 1) for k, br in enumerate(branches)]),
            key: np.concatenate([np.asarray(br.values, float) for br in branches])}
    rms = np.concatenate([np.asarray(br.rms, float) for br in branches])
    names = list(branches[0].names) or [f"q{j + 1}" for j in range(rms.shape[1])]
    forces = set(_force_rows(names))
    for j in range(rms.shape[1]):
        if j in forces:
            cols[f"rms_F_{names[j].split('.', 1)[1].replace('.', '_')}_n"] = rms[:, j]
        else:
            cols[f"rms_{names[j]}_{'um' if j < n_mesh else 'urad'}"] = rms[:, j] * 1e6
    cols["stable"] = np.concatenate([np.asarray(br.stable, bool) for br in branches]).astype(int)
    cols["mu_max"] = np.concatenate([np.max(np.abs(np.asarray(br.multipliers)), axis=1) for br in branches])
    return cols


def output_files(args, system, model, response, key, curve, payload, sweep) -> dict:
    """{name: bytes} of ``--out``."""
    from .._plot_orbits import branch_figure, fold_curve_figure, multipliers_figure  # lazy: matplotlib

    n_mesh = len(as_train(system).meshes)
    ripple = float(np.ravel(np.asarray(system.motor.effective_ripple))[0])
    ze = float(np.asarray(system.motor.ze))
    title = (f"{args.method}: {model.name}, {backlash_label(model)}, {train_label(args, system)},"
             f" {args.excitation} excitation: That = {ripple:g}, Ze = {ze:g}")
    files = {"orbits.json": json.dumps(payload, indent=1).encode(),
             "branch.csv": csv_bytes(branch_columns(response, key, n_mesh)),
             "branch.png": figure_bytes(branch_figure(response.branches, sweep, title,
                                                      coordinates=tuple(range(min(2, n_mesh))),
                                                      labels=response.labels)),
             "multipliers.png": figure_bytes(multipliers_figure(response.branches,
                                                                "Floquet multipliers\n" + title))}
    if curve is not None:
        files["fold_curve.png"] = figure_bytes(fold_curve_figure(curve, "fold curve\n" + title))
    if _force_rows(response.branches[0].names) and key == "rpm":
        files["bearing_forces.png"] = figure_bytes(_bearing_branch_figure(response, system, title))
    return files


def _bearing_branch_figure(response, system, title):
    """A coupled train's bearing forces along the branches (rms, radial and axial, N):
    the sweep's bearing figure (:func:`jaxgear.plotting.bearing_sweep_figure`) with one
    curve per branch of orbits."""
    from types import SimpleNamespace

    from ..plotting import bearing_sweep_figure  # lazy: matplotlib

    branches = {lab: SimpleNamespace(rpm=np.asarray(br.values, float), rms=np.asarray(br.rms, float))
                for br, lab in zip(response.branches, response.labels)}
    return bearing_sweep_figure(SimpleNamespace(branches=branches), as_train(system),
                                "bearing forces of the periodic orbits\n" + title)

