"""The command line on a coupled train (:mod:`jaxgear.model.coupled`): ``config`` and
``modes`` on a coupled file, and what ``sweep`` adds to its JSON and its text (bearing
forces per direction, mesh force components, the peaks named by the crossing behind
them). SI units: N, Hz, rev/min."""

from __future__ import annotations

import json
import sys

import numpy as np

from .._errors import ParameterError
from ..output import csv_bytes, figure_bytes, write_all
from ..speeds import parse_speed
from .common import _emit


def write_coupled(args, system) -> int:
    """``jaxgear config --config FILE`` on a coupled train: the file form written back."""
    from ..io.rotor_writer import rotor_to_toml  # lazy: a fast jaxgear --help

    for flag, given in (("--names", args.names), ("--format paper", args.format == "paper")):
        if given:
            raise ParameterError(f"{flag} does not apply to a coupled train ({args.config}; docs/coupled.md)")
    sys.stdout.write(rotor_to_toml(system))
    return 0


def coupled_modes_command(args, system) -> int:
    """``jaxgear modes`` on a coupled train: frequencies with their kind and whirl."""
    from ..analysis.coupled_modes import coupled_modes  # lazy: a fast jaxgear --help

    rpm = 0.0 if args.rpm is None else float(parse_speed(args.rpm))
    m = coupled_modes(system, rpm)
    d = m.to_dict()
    at = f"at {rpm:g} rpm of the motor shaft, gyroscopic split" if rpm else "at rest"
    lines = [f"Coupled lateral-torsional-axial model of {system.name}, {m.n_dof_text()} {at}:",
             f"{len(d['frequencies_hz'])} modes above 1 Hz, {d['rigid_modes']} rigid-body motions below;"
             " kinetic-energy shares (torsional, lateral, axial, tilt)",
             "  mode  f_n (Hz)    kind        whirl     shares"]
    for i, (f, k, w, s) in enumerate(zip(d["frequencies_hz"], d["kinds"], d["whirl"], d["energy_shares"])):
        lines.append(f"  {i + 1:4d}  {f:10.2f}  {k:<10s}  {w or '-':<8s}  [" + ", ".join(f"{v:.3f}" for v in s) + "]")
    if args.out:
        from ..plotting import coupled_mode_shapes_figure  # lazy: matplotlib

        fig = coupled_mode_shapes_figure(m, system, title=f"{system.name}: modes {at}")
        paths = write_all(args.out, {"mode_shapes.png": figure_bytes(fig),
                                     "modes.json": json.dumps(d, indent=1).encode()})
        lines.append("wrote " + ", ".join(paths))
    _emit(args, d, "\n".join(lines))
    return 0


def coupled_sweep_payload(system, res, payload: dict) -> None:
    """Add to a sweep's ``payload`` what a coupled train gives: per branch the bearing
    forces (``bearing_force_rms_n``/``bearing_force_mean_n``: {bearing: [x, y, z] per
    speed}, N, on the housing) and each mesh's force components (tangential, radial,
    axial, N; ``GearMesh.force_components``); ``bearing_force_peaks``: each bearing's
    largest radial rms per branch, named by the order and the coupled mode whose crossing
    lies nearest (:func:`jaxgear.analysis.coupled_campbell.nearest_crossing`). The rows
    after the meshes are the modal coordinates and the bearing forces."""
    from ..analysis.coupled_campbell import nearest_crossing  # lazy: the analyses load when the command runs

    rows = system.bearing_rows()
    payload["shafts"] = []
    payload["bearings"] = [b.name for b in system.bearings]
    payload["modal_coordinates"] = system.modal_count
    for lab, br in res.branches.items():
        del payload[lab]["shaft_torque_rms_nm"]
        f = br.rms[:, rows].reshape(br.rpm.size, -1, 3)
        fm = br.mean[:, rows].reshape(br.rpm.size, -1, 3)
        payload[lab]["bearing_force_rms_n"] = {b: f[:, i, :].T.tolist() for i, b in enumerate(payload["bearings"])}
        payload[lab]["bearing_force_mean_n"] = {b: fm[:, i, :].T.tolist()
                                                for i, b in enumerate(payload["bearings"])}
        comps = {}
        for j, mesh in enumerate(system.meshes):
            g1, g2 = (system.body(g) for g in mesh.gears)
            c = {k: float(v) for k, v in mesh.force_components(g1.base_radius, g2.base_radius).items()}
            comps[mesh.name] = {k: {"mean": (v * br.force_mean[:, j]).tolist(), "rms": (v * br.force_rms[:, j]).tolist()}
                                for k, v in c.items()}
        payload[lab]["mesh_force_components"] = comps

    mats = tuple(np.asarray(a) for a in system.matrices())
    peaks = []
    for lab, br in res.branches.items():
        f = br.rms[:, rows].reshape(br.rpm.size, -1, 3)
        for i, b in enumerate(payload["bearings"]):
            radial = np.hypot(f[:, i, 0], f[:, i, 1])
            k = int(np.argmax(radial))
            near = nearest_crossing(system, float(br.rpm[k]), matrices=mats)
            peaks.append({"branch": lab, "bearing": b, "rpm": float(br.rpm[k]), "radial_rms_n": float(radial[k]),
                          "at_range_end": bool(k in (0, br.rpm.size - 1)), **near})
    payload["bearing_force_peaks"] = peaks


def coupled_sweep_columns(system, res) -> dict:
    """``sweep.csv`` of a coupled sweep: rpm, then per branch (up, down) each mesh's rms
    deflection (um) and each bearing's mean and rms force in x, y, z (N)."""
    rows = system.bearing_rows()
    first = next(iter(res.branches.values()))
    cols = {"rpm": np.asarray(first.rpm)}
    for lab, br in res.branches.items():
        for j, name in enumerate(system.mesh_names):
            cols[f"{lab}_{name}_rms_um"] = np.asarray(br.rms)[:, j] * 1e6
        f = np.asarray(br.rms)[:, rows].reshape(br.rpm.size, -1, 3)
        fm = np.asarray(br.mean)[:, rows].reshape(br.rpm.size, -1, 3)
        for i, b in enumerate(system.bearings):
            for d, axis in enumerate("xyz"):
                cols[f"{lab}_{b.name}_{axis}_mean_n"] = fm[:, i, d]
                cols[f"{lab}_{b.name}_{axis}_rms_n"] = f[:, i, d]
    return cols


def coupled_sweep_lines(system, payload: dict) -> list[str]:
    """The text lines of a coupled sweep: the modal coordinates and each bearing's peak."""
    lines = []
    lines.append(f"  coupled model: {system.modal_count} modal coordinates (structure modes below"
                 f" {system.modal_cutoff_hz:g} Hz); bearing force rms peaks (radial, N):")
    for p in payload["bearing_force_peaks"]:
        edge = " (the range's end)" if p["at_range_end"] else ""
        lines.append(f"    {p['branch']:4s} {p['bearing']:>12s}: {p['radial_rms_n']:9.4g} N at {p['rpm']:g} rpm{edge}:"
                     f" {p['label']} at {p['frequency_hz']:.1f} Hz meets mode {p['mode']} ({p['mode_hz']:.1f} Hz,"
                     f" {p['kind']}{', ' + p['whirl'] if p['whirl'] else ''})")
    return lines


def coupled_simulate_text(system, hist, payload: dict) -> list[str]:
    """What ``jaxgear simulate`` adds on a coupled train: each bearing's mean and rms force
    over the second half and its largest spectral lines (JSON: ``bearing_force_mean_n``,
    ``bearing_force_rms_n`` as [x, y, z] per bearing, ``bearing_force_lines``), and the
    text lines that name them."""
    from ..analysis.coupled_history import bearing_force_spectrum  # lazy: the analyses load when the command runs

    spec = bearing_force_spectrum(hist, system)
    d = spec.to_dict()
    payload.update({k: d[k] for k in ("directions", "bearing_force_mean_n", "bearing_force_rms_n",
                                      "bearing_force_lines")})
    payload["bearings"] = list(spec.bearings)
    lines = [f"  bearing forces on the housing over the second half ({spec.duration_s:.4g} s), N:",
             f"  {'bearing':>12s}  {'mean x':>9s} {'mean y':>9s} {'mean z':>9s}  {'rms x':>8s} {'rms y':>8s}"
             f" {'rms z':>8s}  largest line (order, amplitude)"]
    for i, b in enumerate(spec.bearings):
        best = max((ln | {"dir": dr} for dr, lns in d["bearing_force_lines"][b].items() for ln in lns),
                   key=lambda ln: ln["amplitude_n"], default=None)
        where = (f"{best['dir']} order {best['order']:.2f} ({best['frequency_hz']:.0f} Hz), {best['amplitude_n']:.4g} N"
                 if best else "-")
        lines.append(f"  {b:>12s}  " + " ".join(f"{v:9.4g}" for v in spec.mean[i]) + "  "
                     + " ".join(f"{v:8.4g}" for v in spec.rms[i]) + f"  {where}")
    return lines


def coupled_simulate_files(system, hist, title: str) -> dict:
    """``simulate.csv`` (t, each mesh's deflection and force, each bearing's force in x, y,
    z; SI) and ``bearing_spectrum.png`` of a coupled train's run."""
    from ..analysis.coupled_history import bearing_force_spectrum, bearing_forces  # lazy: the analyses load when the command runs
    from ..plotting import bearing_spectrum_figure  # lazy: matplotlib

    cols = {"t_s": np.asarray(hist.t)}
    for j, name in enumerate(system.mesh_names):
        cols[f"q_{name}_m"] = np.asarray(hist.q)[:, j]
        cols[f"F_{name}_n"] = np.asarray(hist.force)[:, j]
    f = bearing_forces(hist, system)
    for i, b in enumerate(system.bearings):
        for d, axis in enumerate("xyz"):
            cols[f"F_{b.name}_{axis}_n"] = f[:, i, d]
    fig = bearing_spectrum_figure(bearing_force_spectrum(hist, system), title)
    return {"simulate.csv": csv_bytes(cols), "bearing_spectrum.png": figure_bytes(fig)}


def coupled_transient_text(system, res, payload: dict) -> list[str]:
    """What ``jaxgear transient`` adds on a coupled train: each bearing's force before the
    reversal and its peaks after it (JSON: ``bearing_force_before_n``, ``bearing_force_peak_n``
    as [x, y, z] per bearing, ``bearing_radial_peak_ratio``), and the text lines that say so."""
    from ..analysis.coupled_history import transient_bearing_loads  # lazy: the analyses load when the command runs

    d = transient_bearing_loads(res, system)
    payload.update(d)
    payload["bearings"] = [b.name for b in system.bearings]
    lines = ["  bearing forces on the housing, N (before: mean of the steady run; peak: largest |F| after t*):",
             f"  {'bearing':>12s}  {'radial before':>13s} {'radial peak':>11s} {'ratio':>6s}  {'axial before':>12s}"
             f" {'axial peak':>10s}"]
    for b in payload["bearings"]:
        f0, fp = d["bearing_force_before_n"][b], d["bearing_force_peak_n"][b]
        ratio = d["bearing_radial_peak_ratio"][b]
        lines.append(f"  {b:>12s}  {np.hypot(f0[0], f0[1]):13.5g} {np.hypot(fp[0], fp[1]):11.5g}"
                     f" {'-' if ratio is None else format(ratio, '6.2f'):>6s}  {f0[2]:12.5g} {fp[2]:10.5g}")
    return lines
