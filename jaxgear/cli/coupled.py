"""The command line on a coupled train (:mod:`jaxgear.model.coupled`): ``config`` and
``modes`` on a coupled file, and what ``sweep`` adds to its JSON and its text (bearing
forces per direction, mesh force components, the peaks named by the crossing behind
them). SI units: N, Hz, rev/min."""

from __future__ import annotations

import json
import sys

import numpy as np

from .._errors import ParameterError
from ..output import figure_bytes, write_all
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
