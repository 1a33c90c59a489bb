"""Command-line pieces of the linear analyses: ``jaxgear campbell`` and ``sweep --method linear``.

``jaxgear/cli/app.py`` wires them in:

* :func:`add_campbell_command` adds ``jaxgear campbell`` to the subparsers;
* :func:`cmd_campbell` runs it: the crossings of the excitation orders with the
  natural frequencies as a table, ``--json``, ``--out DIR`` (campbell.png, campbell.json);
* :func:`cmd_sweep_linear` is ``jaxgear sweep --method linear``: the frequency-domain
  rms of every coordinate over the speed grid (:func:`jaxgear.analysis.linear.linear_sweep`);
* :func:`check_out_dir` (from :mod:`jaxgear.io.files`) refuses an ``--out`` that cannot be a
  folder before any work.
"""

from __future__ import annotations

import argparse
import json
import time
import types

import numpy as np

from .._errors import ParameterError
from ..io.files import check_out_dir
from ..io.output import csv_bytes, figure_bytes, write_all
from ..io.speeds import parse_rpm, parse_span
from ..model.graph import as_train
from ..model.mechanics import is_grounded
from . import common as cli
from .common import LINEAR_MODEL_HELP, ZE_HELP, add_model_option, linear_dof


def parse_rpm_span(text: str):
    """``"min:max"`` (rev/min) to two floats, 0 < min < max: :func:`jaxgear.io.speeds.parse_span`
    of ``--rpm``, ordered."""
    return parse_span(text, "--rpm", ordered=True)


def add_campbell_command(subparsers, common) -> argparse.ArgumentParser:
    """Add ``campbell`` to ``subparsers``; ``common(parser)`` adds the drivetrain options."""
    c = subparsers.add_parser(
        "campbell", help="Campbell diagram: mesh/ripple orders against the natural frequencies",
        description="Natural frequencies of the linearised model (every mesh in contact, mean"
                    " stiffness) against the excitation lines f = order rpm / 60: every mesh order"
                    " and its harmonics, and the motor ripple order Ze. Lists the speeds where a"
                    " line crosses a natural frequency.")
    common(c)
    c.add_argument("--rpm", default="1000:20000", metavar="MIN:MAX",
                   help="motor speed range in rev/min (default 1000:20000)")
    add_model_option(c, None, LINEAR_MODEL_HELP)
    c.add_argument("--harmonics", type=int, default=3, help="mesh harmonics per mesh (default 3)")
    c.add_argument("--ze", type=float, default=None, help=ZE_HELP)
    c.add_argument("--out", metavar="DIR", help="write campbell.png and campbell.json here")
    c.add_argument("--points", type=int, default=41,
                   help="coupled trains: speeds of the grid (default 41)")
    c.set_defaults(func=cmd_campbell, command_name="campbell")
    return c


def crossings_table(result) -> str:
    """Plain-text table of the crossings: rpm, order, mode, Hz."""
    w = max([12] + [len(c.label) for c in result.crossings])     # grouped meshes' labels are long
    lines = [f"  {'rpm':>9s}  {'order':<{w}s} {'per rev':>8s}  {'mode':>4s}  {'f_n (Hz)':>9s}"]
    for c in result.crossings:
        lines.append(f"  {c.rpm:9.1f}  {c.label:<{w}s} {c.order:8.4g}  {c.mode:4d}  {c.frequency_hz:9.2f}")
    if not result.crossings:
        lines.append("  (no crossing in the speed range)")
    return "\n".join(lines)


def _model_text(model):
    return {"drive": "drive-mode (balanced load)", "general": "general (driveline to ground)"}[model]


def cmd_campbell(args) -> int:
    """``jaxgear campbell``: crossings table, ``--json``, ``--out`` (png + json)."""
    from ..analysis.campbell import campbell  # lazy: analysis layer (jaxgear --help stays fast)

    lo, hi = parse_rpm_span(args.rpm)
    if args.harmonics < 1:
        raise ParameterError(f"--harmonics {args.harmonics}: need 1 or more")
    check_out_dir(args.out)
    system = cli.build_system(args, ze=args.ze)
    if cli.is_coupled(system):
        return _coupled_campbell(args, system, lo, hi)
    res = campbell(system, lo, hi, dof=linear_dof(args.model), harmonics=args.harmonics)
    d = res.to_dict()
    f = ", ".join(f"{x:.2f}" for x in res.frequencies_hz)
    orders = ", ".join(f"{o.label} = {o.order:.4g}" for o in res.orders)
    text = [f"Campbell diagram, {_model_text(res.model)} model, {lo:g}-{hi:g} rpm",
            f"  natural frequencies (Hz): {f}",
            f"  orders per motor revolution: {orders}",
            f"  {len(res.crossings)} crossings (rpm = 60 f_n / order):",
            crossings_table(res)]
    if args.out:
        from ..plotting import campbell_figure  # lazy: matplotlib

        ze = float(np.asarray(system.motor.ze))
        fig = campbell_figure(res, f"Campbell diagram: {_model_text(res.model)} model,"
                                   f" {float(np.asarray(system.motor.torque)):g} N m, Ze = {ze:g}")
        paths = write_all(args.out, {"campbell.png": figure_bytes(fig),
                                     "campbell.json": json.dumps(d, indent=1).encode()})
        text.append("wrote " + ", ".join(paths))
    cli._emit(args, d, "\n".join(text))
    return 0


def _coupled_campbell(args, system, lo, hi) -> int:
    """``jaxgear campbell`` on a coupled train: the gyroscopic split over speed."""
    from ..analysis.coupled_campbell import coupled_campbell  # lazy: analysis layer

    res = coupled_campbell(system, lo, hi, points=args.points, harmonics=args.harmonics)
    d = res.to_dict()
    orders = ", ".join(f"{o.label} = {o.order:.4g}" for o in res.orders)
    text = [f"Campbell diagram, coupled model of {system.name}, {lo:g}-{hi:g} rpm of the motor shaft,"
            f" {res.rpm.size} speeds, {res.frequencies_hz.shape[1]} branches (by rank)",
            f"  orders per motor revolution: {orders}",
            f"  {len(res.crossings)} crossings:",
            f"  {'rpm':>9s}  {'order':<16s} {'per rev':>8s}  {'branch':>6s}  {'f (Hz)':>9s}  kind, whirl"]
    for c in res.crossings:
        text.append(f"  {c.rpm:9.1f}  {c.label:<16s} {c.order:8.4g}  {c.branch:6d}  {c.frequency_hz:9.2f}"
                    f"  {c.kind}{', ' + c.whirl if c.whirl else ''}")
    if args.out:
        from ..plotting import coupled_campbell_figure  # lazy: matplotlib

        fig = coupled_campbell_figure(res)
        paths = write_all(args.out, {"campbell.png": figure_bytes(fig),
                                     "campbell.json": json.dumps(d, indent=1).encode()})
        text.append("wrote " + ", ".join(paths))
    cli._emit(args, d, "\n".join(text))
    return 0


def peak_table(system, res) -> list:
    """Where each bearing's force peaks, and why: per bearing and direction, the speed of
    the largest rms, the harmonic that carries most of it (its order and source), its
    frequency ``order rpm / 60`` and the coupled mode nearest to it at that speed
    (:func:`jaxgear.analysis.coupled_modes.coupled_modes`): a peak sits where an order
    line meets a mode on the Campbell diagram."""
    from ..analysis.coupled_modes import coupled_modes  # lazy: analysis layer

    rpm = np.asarray(res.rpm)
    rms = np.asarray(res.bearing_force_rms())
    amp = np.abs(np.asarray(res.bearing[..., :3]))
    orders = np.asarray(res.orders)
    mats = tuple(np.asarray(a) for a in system.matrices())
    cache, out = {}, []
    for b, name in enumerate(res.bearings):
        for d, direction in enumerate("xyz"):
            if not np.any(rms[:, b, d] > 0):
                continue
            s = int(np.argmax(rms[:, b, d]))
            h = int(np.argmax(amp[s, :, b, d]))
            f = float(orders[h] * rpm[s] / 60.0)
            if s not in cache:
                cache[s] = coupled_modes(system, float(rpm[s]), matrices=mats)
            md = cache[s]
            fn = np.asarray(md.frequencies_hz)
            k = int(np.argmin(np.abs(fn - f)))
            out.append({"bearing": name, "direction": direction, "rpm": float(rpm[s]),
                        "at_range_end": bool(s in (0, rpm.size - 1)),
                        "rms_n": float(rms[s, b, d]), "order": float(orders[h]), "source": res.sources[h],
                        "frequency_hz": f, "mode": k + 1, "mode_hz": float(fn[k]), "mode_kind": md.kinds[k],
                        "mode_whirl": md.whirl[k]})
    return out


def _coupled_linear_sweep(args, system, rpm) -> int:
    """``jaxgear sweep --method linear`` on a coupled train: mesh deflections and the
    dynamic force at every bearing, with the peaks named by the mode and order behind them."""
    from ..analysis.coupled_response import coupled_linear_response  # lazy: analysis layer

    t0 = time.perf_counter()
    res = coupled_linear_response(system, rpm)
    t1 = time.perf_counter()
    payload = res.to_dict()
    payload["timing_s"] = {"first_call": round(t1 - t0, 4)}
    peaks = peak_table(system, res)
    payload["peaks"] = peaks
    q = np.asarray(res.mesh_rms())
    lines = [f"linear sweep, coupled model of {system.name}, {cli.excitation_label(args)}, over"
             f" {rpm[0]:g}-{rpm[-1]:g} rpm ({rpm.size} speeds): {t1 - t0:.2f} s",
             "  every mesh in contact at mean stiffness; rms about the mean"]
    for j, n in enumerate(res.meshes):
        i = int(np.argmax(q[:, j]))
        lines.append(f"  mesh {n}: peak rms {q[i, j] * 1e6:.4g} um at {rpm[i]:g} rpm")
    lines.append("  bearing force peaks (rms, N): where an order meets a coupled mode")
    for p in peaks:
        edge = " (the range's end: the resonance lies beyond)" if p["at_range_end"] else ""
        lines.append(f"  {p['bearing']:>12s} {p['direction']}: {p['rms_n']:9.4g} N at {p['rpm']:8.1f} rpm{edge},"
                     f" {p['source']} order {p['order']:.4g} at {p['frequency_hz']:.1f} Hz ~ mode {p['mode']}"
                     f" ({p['mode_hz']:.1f} Hz, {p['mode_kind']}{', ' + p['mode_whirl'] if p['mode_whirl'] else ''})")
    if args.out:
        from ..plotting import bearing_force_figure  # lazy: matplotlib

        cols = {"rpm": rpm}
        for j, n in enumerate(res.meshes):
            cols[f"{n}_rms_um"] = q[:, j] * 1e6
        b = np.asarray(res.bearing_force_rms())
        for i, n in enumerate(res.bearings):
            for d, direction in enumerate("xyz"):
                cols[f"{n}_{direction}_rms_n"] = b[:, i, d]
        fig = bearing_force_figure(res, f"{system.name}: dynamic bearing forces, {cli.excitation_label(args)}")
        paths = write_all(args.out, {"bearing_forces.png": figure_bytes(fig), "sweep.csv": csv_bytes(cols),
                                     "sweep.json": json.dumps(payload, indent=1).encode()})
        lines.append("wrote " + ", ".join(paths))
    cli._emit(args, payload, "\n".join(lines))
    return 0


def cmd_sweep_linear(args) -> int:
    """``jaxgear sweep --method linear``: rms of every coordinate, frequency domain, no up/down."""
    from ..analysis.campbell import campbell  # lazy: analysis layer (jaxgear --help stays fast)
    from ..analysis.linear import linear_sweep  # lazy: analysis layer

    check_out_dir(args.out)
    rpm = parse_rpm(args.rpm)
    system = cli.build_system(args, ripple=args.ripple, ze=args.ze)
    if cli.is_coupled(system):
        return _coupled_linear_sweep(args, system, rpm)
    dof = 3 if args.model == "3dof" else 2
    train = as_train(system)
    names = list(train.coordinate_names(is_grounded(train, dof)))
    n_mesh = len(train.meshes)
    t0 = time.perf_counter()
    rms = linear_sweep(system, rpm, dof)
    t1 = time.perf_counter()
    rms = linear_sweep(system, rpm, dof)            # again, compiled: the warm time
    t2 = time.perf_counter()
    units = ["um"] * n_mesh + ["urad"] * (len(names) - n_mesh)
    timing = {"first_call": round(t1 - t0, 4), "warm": round(t2 - t1, 6)}
    payload = {"method": "linear", "rpm": rpm.tolist(), "coordinates": names, "units": units,
               "meshes": names[:n_mesh], "shafts": names[n_mesh:],
               "rms_um": (rms[:, :n_mesh].T * 1e6).tolist(), "timing_s": timing}
    if len(names) > n_mesh:             # shaft twists are angles: their own key, in urad
        payload["shaft_rms_urad"] = (rms[:, n_mesh:].T * 1e6).tolist()
    label = {"nti": "drive-mode", "ntv": "drive-mode, mean stiffness", "3dof": "general"}[args.model]
    lines = [f"linear ({label}) sweep, {cli.train_label(args, system)}, {cli.excitation_label(args)},"
             f" over {rpm[0]:g}-{rpm[-1]:g} rpm ({rpm.size} speeds):"
             f" {1e3 * (t2 - t1):.2f} ms warm ({t1 - t0:.2f} s first call, with compile)",
             "  every mesh in contact at mean stiffness; rms about the mean, no up/down branches"]
    for j, n in enumerate(names):
        i = int(np.argmax(rms[:, j]))
        lines.append(f"  {n:10s}: peak rms {rms[i, j] * 1e6:.4g} {units[j]} at {rpm[i]:g} rpm")
    if args.out:
        from ..plotting import sweep_figure  # lazy: matplotlib

        cols = {"rpm": rpm}
        for j, n in enumerate(names):
            cols[f"rms_{n}_{units[j]}"] = rms[:, j] * 1e6
        branch = types.SimpleNamespace(rpm=rpm, rms=rms)
        lo, hi = float(rpm[0]), float(rpm[-1])
        marks = []
        if hi > lo:
            res = campbell(system, lo, hi, dof=dof, harmonics=1)
            marks = [(c.rpm, f"{c.label.split(' x')[0]} = fn{c.mode}") for c in res.crossings]
        ze = float(np.asarray(system.motor.ze))
        fig = sweep_figure([("linear", branch, {"color": "C0", "lw": 1.0})], marks,
                           f"linear ({label}): {float(np.asarray(system.motor.torque)):g} Nm,"
                           f" That = {float(np.asarray(system.motor.effective_ripple[0])):g}, Ze = {ze:g}",
                           coordinates=tuple(range(n_mesh)),
                           ylabels=[f"{n} rms (um)" for n in names[:n_mesh]])
        paths = write_all(args.out, {"sweep.csv": csv_bytes(cols), "sweep.png": figure_bytes(fig)})
        lines.append("wrote " + ", ".join(paths))
    cli._emit(args, payload, "\n".join(lines))
    return 0


__all__ = ["add_campbell_command", "cmd_campbell", "cmd_sweep_linear", "check_out_dir",
           "crossings_table", "parse_rpm_span"]
