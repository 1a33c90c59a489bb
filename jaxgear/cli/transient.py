"""Command-line pieces of the drive-regen transient (paper Sec. 4, Figs. 13-15).

``jaxgear/cli/app.py`` wires them in:

* :func:`add_transient_command` adds ``jaxgear transient`` to the subparsers;
* :func:`cmd_transient` runs it;
* :func:`run_transient_figure` / :func:`reproduce_transient` redraw Fig. 13, 14 or 15
  (``jaxgear reproduce fig13|fig14|fig15``), which :mod:`jaxgear.figures` computes.
"""

from __future__ import annotations

import argparse
import copy
import json

import numpy as np

from .._errors import ParameterError
from ..output import csv_bytes, figure_bytes, history_columns as output_history_columns, write_all
from ..speeds import parse_speed
from . import common as cli
from .common import RIPPLE_HELP, ZE_HELP, check_out_dir, is_coupled, with_ltca_report
from .coupled import coupled_transient_text

FIGURES = cli.TRANSIENT_FIGURES


def add_transient_command(subparsers, common) -> argparse.ArgumentParser:
    """Add ``transient`` to ``subparsers``; ``common(parser)`` adds the drivetrain options."""
    c = subparsers.add_parser(
        "transient", help="drive-regen torque reversal with vibro-impacts (3-DOF, Sec. 4)",
        description="Torque reversal of Eq. (10) on the 3-DOF model, from a steady motion at"
                    " constant speed. The paper's tables take its transient damping (alpha 10,"
                    " beta 28e-7, Sec. 4) by default; a --config file its own [damping];"
                    " --damping names a preset for either.")
    common(c)
    c.add_argument("--regen-torque", type=float, default=None,
                   help="mean torque after t* (N m; default minus --torque). Regen-to-drive:"
                        " --torque -200 --regen-torque 200")
    c.add_argument("--ripple", type=float, default=None, help=RIPPLE_HELP)
    c.add_argument("--ze", type=float, default=None, help=ZE_HELP)
    c.add_argument("--rpm", required=True, help="input speed Omega1 (rev/min), one speed")
    c.add_argument("--tstar", type=float, default=0.05, help="reversal instant t* (s, default 0.05)")
    c.add_argument("--ramp", type=float, default=0.0, help="reversal duration (s, default 0: a step)")
    c.add_argument("--back", type=float, default=None, metavar="S",
                   help="second reversal back to --torque at this time (s): drive-regen-drive")
    c.add_argument("--duration", type=float, default=0.45, help="recorded time from the steady start (s)")
    c.add_argument("--start", choices=["lower", "upper"], default="lower",
                   help="steady motion before t*: lower (from the static equilibrium) or upper"
                        " (impacting branch, found by kicking the pinion)")
    c.add_argument("--settle", type=float, default=None,
                   help="settling time before the record (s, default 0.3)")
    c.add_argument("--out", metavar="DIR",
                   help="write transient.csv and transient_{displacements,forces,spectrograms}.png"
                        " (a coupled train: also transient_bearing_forces.png)")
    # the paper's tables take Sec. 4's set; a --config file keeps its own (common.damping_asked)
    c.set_defaults(func=cmd_transient, damping="transient")
    return c


def _system_and_scenario(args):
    from ..analysis.transient import Scenario  # lazy: diffrax

    torque = args.torque
    if args.config is None and torque is not None and torque < 0:
        # the paper's tables hold for a positive load; look them up at |torque|
        a = copy.copy(args)
        a.torque = -torque
        system = cli.build_system(a, ripple=args.ripple, ze=args.ze)
    else:
        system = cli.build_system(args, ripple=args.ripple, ze=args.ze)
        if torque is None:
            torque = float(np.asarray(system.motor.torque))
    regen = -torque if args.regen_torque is None else args.regen_torque
    if args.back is None:
        scen = Scenario(torques=(torque, regen), times=(args.tstar,), ramp=args.ramp)
    else:
        scen = Scenario(torques=(torque, regen, torque), times=(args.tstar, args.back), ramp=args.ramp)
    return system, scen


def _fmt(v, spec):
    return "-" if v is None else format(v, spec)


def metrics_text(m: dict, names=None, driveline: str | None = None) -> str:
    """Plain-text table of :func:`jaxgear.analysis.transient.reversal_metrics`; ``driveline``
    names the load shaft whose twist gives the dominant frequency."""
    rows = [("impacts after t*", "impacts", "d"),
            ("double-sided cycles", "drive_side_returns", "d"),
            ("peak |F| / Fbar", "peak_force_ratio", ".2f"),
            ("arrival on new flank (s)", "arrival_time_s", ".4f"),
            ("settle time (s)", "settle_time_s", ".4f")]
    n = len(m["impacts"])
    names = list(names) if names else [f"mesh {j + 1}" for j in range(n)]
    lines = [f"  {'':26s} " + " ".join(f"{x:>9s}" for x in names)]
    for label, key, spec in rows:
        lines.append(f"  {label:26s} " + " ".join(f"{_fmt(v, spec):>9s}" for v in m[key]))
    lines.append(f"  {'motion before / after':26s} " + " ".join(
        f"{(a or '-'):>4s}/{b:<4s}" for a, b in zip(m["motion_before"], m["motion_after"])))
    f = m["xi_dominant_hz"]
    lines.append(f"  driveline{f' ({driveline})' if driveline else ''} dominant frequency after t*: "
                 + (f"{f:.2f} Hz" if f is not None else "none resolved (under two cycles after t*)"))
    return "\n".join(lines)


def history_columns(result) -> dict:
    """CSV columns of a transient history (SI units)."""
    from ..analysis.transient import contact_states  # lazy: diffrax

    h = result.history
    return output_history_columns(h, contact_states(h.relative, h.half_backlash))


def result_figures(result, title: str) -> dict:
    """{stem: Figure} of the three transient figures."""
    from .._plot_transient import displacement_figure, force_figure, spectrogram_figure  # lazy: matplotlib

    return {"displacements": displacement_figure(result, title),
            "forces": force_figure(result, title),
            "spectrograms": spectrogram_figure(result, title)}


def cmd_transient(args) -> int:
    """``jaxgear transient``: run a reversal, print metrics (``--json``), write ``--out``."""
    from ..model.equations import make_model  # lazy: a fast jaxgear --help
    from ..analysis.transient import JSON_KEYS, run_transient, transient_metrics  # lazy: diffrax

    check_out_dir(args.out)
    rpm = parse_speed(args.rpm)
    system, scen = _system_and_scenario(args)
    model = make_model("3dof")
    kw = {} if args.settle is None else {"settle": args.settle}
    res = run_transient(system, model, rpm, scen, args.duration, start=args.start, **kw)
    m = transient_metrics(res)
    payload = {k: m[k] for k in JSON_KEYS}
    if "reversals" in m:
        payload["reversals"] = [{k: r[k] for k in JSON_KEYS} for r in m["reversals"]]
    tq = " -> ".join(f"{t:g}" for t in scen.torques)
    alpha, beta = float(np.asarray(system.alpha)), float(np.asarray(system.beta))
    text = [f"general-model transient at {rpm:g} rpm, {tq} N m, t* = "
            + ", ".join(f"{t:g}" for t in scen.times) + f" s, ramp {scen.ramp:g} s;"
            f" start {res.start.branch} ({', '.join(res.start.motion)}), alpha {alpha:g}, beta {beta:g}"
            f" ({res.history.num_steps} steps)"]
    blocks = m.get("reversals", [m])
    for i, r in enumerate(blocks):
        if len(blocks) > 1:
            text.append(f" reversal {i + 1} at {float(scen.times[i]):g} s:")
        text.append(metrics_text(r, res.history.names[:len(r["impacts"])], res.driveline))

    coupled = is_coupled(system)
    if coupled:                       # the bearings' forces through the clunk
        text += coupled_transient_text(system, res, payload)
    payload = with_ltca_report(args, payload)
    if args.out:
        title = f"{rpm:g} rpm, {tq} N m"
        files = {"transient.csv": csv_bytes(history_columns(res))}
        files.update({f"transient_{k}.png": figure_bytes(f) for k, f in result_figures(res, title).items()})
        if coupled:
            from ..plotting import transient_bearing_figure  # lazy: matplotlib

            files["transient_bearing_forces.png"] = figure_bytes(transient_bearing_figure(res, system, title))
        files["transient.json"] = json.dumps(payload, indent=1).encode()
        text.append("wrote " + ", ".join(write_all(args.out, files)))
    if args.json:
        print(json.dumps(payload))
    else:
        print("\n".join(text))
    return 0


# ---- the paper's figures -------------------------------------------------------------
def run_transient_figure(name: str, progress=None):
    """Compute Fig. 13, 14 or 15 of the paper: ``({stem: Figure}, summary dict)``, through the
    default figure runner (:meth:`jaxgear.figures.FigureRunner.run_transient_figure`, which
    also says what each figure shows). ``progress(done, total)`` is called after each
    reversal instant tried for fig15."""
    from .. import figures  # lazy: a fast jaxgear --help

    if name not in FIGURES:
        raise ParameterError(f"figure = {name!r}: choose one of {', '.join(FIGURES)}")
    return figures.DEFAULT_RUNNER.run_transient_figure(name, progress)


def __getattr__(name: str):
    """``FIG13`` and ``FIG15``, the cases of the transient figures, live with the figures
    (:mod:`jaxgear.figures`); they are read from there on first use."""
    if name in ("FIG13", "FIG15"):
        from .. import figures  # lazy: a fast jaxgear --help

        return getattr(figures, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def reproduce_transient(name: str, out_dir, progress=None) -> list[str]:
    """Write ``{name}.png`` and ``{name}.json`` (the metrics) into ``out_dir``; return the paths."""
    figs, summary = run_transient_figure(name, progress)
    files = {f"{stem}.png": figure_bytes(f) for stem, f in figs.items()}
    files[f"{name}.json"] = json.dumps(summary, indent=1).encode()
    return write_all(out_dir, files)
