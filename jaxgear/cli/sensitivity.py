"""Command-line pieces of ``jaxgear sensitivity`` (exact derivatives of a steady objective).

``jaxgear/cli/app.py`` wires them in::

    from .sensitivity import add_sensitivity_command
    add_sensitivity_command(sub, _common)

Example::

    jaxgear sensitivity --train A --torque 200 --ripple 0.3 --ze 12 --rpm 5000:9000:50 \\
        --objective band-rms --wrt I1,I23,I4,ze,ripple --json

prints ``{"objective": J, "gradient": {"I1": dJ/dI1, ...}, "elasticity": {"I1":
d ln J / d ln I1, ...}, ...}`` in SI units (J in m for the rms objectives).
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from .._errors import ParameterError

OBJECTIVE_HELP = ("rms (one speed: --at, or a single --rpm), band-rms (mean over the speeds),"
                  " band-peak (smooth max over the speeds), force-peak (smooth peak of |F_j|/Fbar_j)")


def add_sensitivity_command(subparsers, common) -> argparse.ArgumentParser:
    """Add ``sensitivity`` to ``subparsers``; ``common(parser)`` adds the drivetrain options."""
    c = subparsers.add_parser(
        "sensitivity", help="exact derivatives of a steady-state objective with respect to the design",
        description="Objective over the steady response (smoothed backlash, continuation start"
                    " states) and its derivatives by automatic differentiation, with the"
                    " elasticities d ln J / d ln p. SI units.")
    common(c)
    c.add_argument("--ripple", type=float, default=None, help="ripple ratio That (default 0)")
    c.add_argument("--ze", type=float, default=None, help="ripple order Ze (default 12)")
    c.add_argument("--rpm", default="5000:9000:100",
                   help="speeds in rev/min: start:stop:step (stop included) or a comma list")
    c.add_argument("--at", type=float, default=None,
                   help="for --objective rms: the speed (rev/min) on the --rpm sweep's branch")
    c.add_argument("--objective", default="band-rms", help=OBJECTIVE_HELP)
    c.add_argument("--wrt", default="I1,I23,I4,ze,ripple",
                   help="comma list of parameters: I1, I23, I4, ze, ripple, ripple_phase, b1, b2,"
                        " alpha, beta, k1, k2, kt (3dof), crown (default I1,I23,I4,ze,ripple);"
                        " with --excitation ltca also profile_crown1/2, lead_crown1/2,"
                        " tip_relief1/2 (m) in place of k1, k2, crown")
    c.add_argument("--coordinate", type=int, default=1,
                   help="q_j of the rms objectives, or mesh j of force-peak (1 or 2; 3 = xi in 3dof)")
    c.add_argument("--branch", choices=["up", "down", "both", "equilibrium"], default="up",
                   help="start states: continuation sweep up (lower branch), down (upper), both,"
                        " or every speed from the static equilibrium (default up)")
    c.add_argument("--model", choices=["nti", "ntv", "3dof"], default="nti")
    c.add_argument("--backlash", choices=["smooth", "exact"], default="smooth",
                   help="smooth (default for gradients) or exact (forward mode, only where no"
                        " mesh separates)")
    c.add_argument("--width", type=float, default=None,
                   help="smoothing width of the smooth backlash (m, default 1e-6)")
    c.add_argument("--mode", choices=["reverse", "forward"], default=None,
                   help="automatic differentiation mode (default reverse; forward for exact)")
    c.add_argument("--steps-per-cycle", type=int, default=None,
                   help="RK4 steps per period of the fastest excitation (default 32)")
    c.add_argument("--measure-revs", type=float, default=8.0,
                   help="Hann-weighted measuring window in revolutions (default 8)")
    c.add_argument("--check-fd", action="store_true",
                   help="also compute central finite differences and their relative difference")
    c.add_argument("--out", metavar="DIR",
                   help="write sensitivity.json and sensitivity.png (elasticities as bars) here")
    c.set_defaults(func=cmd_sensitivity)
    return c


def _build(args):
    from . import common as cli
    from ..analysis.design import check_names, get_params
    from ..model.equations import make_model
    from ..analysis.sensitivity import GRADIENT_STEPS_PER_CYCLE, GRADIENT_WIDTH, gradient_windows, make_objective
    from ..analysis.sweep import parse_rpm_range

    system = cli.build_system(args, ripple=args.ripple, ze=args.ze)
    design = None
    if getattr(args, "excitation", "tables") != "tables":
        from .ltca import apply_excitation, modifications_from_args
        from ..analysis.design import ContactDesign

        system = apply_excitation(system, args)
        train = getattr(args, "train", None) if getattr(args, "config", None) is None else None
        design = ContactDesign(modifications_from_args(args, train),
                               definition=getattr(args, "ltca_definition", None) or "secant")
        names = design.check(args.wrt)
        for n in names:
            design.get(system, n)
    else:
        from ..analysis.design import CONTACT_PARAMETERS

        contact = [n.strip() for n in args.wrt.split(",") if n.strip() in CONTACT_PARAMETERS]
        if contact:
            raise ParameterError(f"--wrt {contact[0]}: the tooth modifications are parameters of the"
                                 " contact model: add --excitation ltca")
        names = check_names(args.wrt)
        get_params(system, names)      # refuses e.g. crown off the family before any run
    rpm = parse_rpm_range(args.rpm)
    n_coord = 2 if args.objective == "force-peak" else (3 if args.model == "3dof" else 2)
    if not 1 <= args.coordinate <= n_coord:
        what = "mesh" if args.objective == "force-peak" else "coordinate (q1, q2[, xi])"
        raise ParameterError(f"--coordinate {args.coordinate}: choose a {what} 1..{n_coord}")
    if args.backlash == "smooth":
        model = make_model(args.model, "smooth", width=GRADIENT_WIDTH if args.width is None else args.width)
    else:
        if args.width is not None:
            raise ParameterError(f"--width {args.width!r}: the width applies to --backlash smooth only")
        model = make_model(args.model, "exact")
    if "kt" in names and not model.grounded:
        raise ParameterError("--wrt kt: kt enters the 3-DOF model only; add --model 3dof")
    spc = GRADIENT_STEPS_PER_CYCLE if args.steps_per_cycle is None else args.steps_per_cycle
    at = args.at
    if args.objective == "rms" and at is None:
        if rpm.size != 1:
            raise ParameterError(f"--objective rms is at one speed: give --at RPM or a single --rpm"
                                 f" (got {rpm.size} speeds)")
        at = float(rpm[0])
    if at is not None and args.objective != "rms":
        raise ParameterError(f"--at {at!r}: only --objective rms is at one speed")
    windows = gradient_windows(system, rpm, steps_per_cycle=spc, measure_revs=args.measure_revs)
    from ..analysis.sweep import terminal_progress

    progress = None if args.branch == "equilibrium" else terminal_progress(f"start states ({args.branch})")
    objective = make_objective(args.objective, system, model, rpm, coordinate=args.coordinate - 1,
                               branch=args.branch, at=at, windows=windows, progress=progress)
    return system, model, objective, names, rpm, design


def _status(text: str) -> None:
    """One line of progress on a terminal's stderr (nothing when stderr is not a terminal)."""
    if sys.stderr.isatty():
        print(text, file=sys.stderr, flush=True)


def run_sensitivity(args) -> dict:
    """The payload of ``jaxgear sensitivity`` (a dict ready for JSON)."""
    from ..analysis.design import get_param
    from ..analysis.sensitivity import elasticities, exact_is_smooth, finite_differences, value_and_gradient

    system, model, objective, names, rpm, design = _build(args)
    mode = args.mode or ("forward" if args.backlash == "exact" else "reverse")
    _status(f"differentiating ({mode} mode, {objective.starts.size} runs, {len(names)} parameters) ...")
    value, grad = value_and_gradient(objective, system, names, mode=mode, design=design)
    smooth_run, why = exact_is_smooth(objective, system)
    payload = {
        "objective": value,
        "gradient": grad,
        "elasticity": elasticities(value, grad, system, design=design),
        "unit": objective.unit,
        "kind": args.objective,
        "values": {n: float(np.asarray(get_param(system, n) if design is None else design.get(system, n)))
                   for n in names},
        "rpm": {"min": float(rpm.min()), "max": float(rpm.max()), "count": int(rpm.size),
                **({"at": float(objective.starts.rpm[0])} if args.objective == "rms" else {})},
        "branch": args.branch,
        "model": f"{args.model}/{args.backlash}" + (f" (width {model.backlash.width:g} m)"
                                                    if args.backlash == "smooth" else ""),
        "mode": mode,
        "separation": not smooth_run,
        "windows": objective.windows.note,
    }
    if args.check_fd:
        _status(f"central differences ({2 * len(names)} perturbed designs) ...")
        fd = finite_differences(objective, system, names, design=design)
        payload["finite_difference"] = fd
        payload["fd_relative_difference"] = {n: abs(grad[n] - fd[n]) / max(abs(fd[n]), 1e-300)
                                             for n in names}
    return payload


def text_report(p: dict) -> str:
    """Plain-text form of a :func:`run_sensitivity` payload."""
    unit = p["unit"]
    scale, shown = (1e6, "um") if unit == "m" else (1.0, unit)
    where = (f"at {p['rpm']['at']:g} rpm" if "at" in p["rpm"] else
             f"over {p['rpm']['min']:g}-{p['rpm']['max']:g} rpm ({p['rpm']['count']} speeds)")
    w = max([13] + [len(n) for n in p["gradient"]])
    lines = [f"{p['kind']} {where}, {p['branch']} branch, {p['model']}, {p['mode']} mode:"
             f" J = {p['objective'] * scale:.6g} {shown}"
             + ("; a mesh separates" if p["separation"] else "; no mesh separates"),
             f"  windows: {p['windows']}",
             f"  {'parameter':{w}s} {'value':>13s} {'dJ/dp (SI)':>14s} {'d ln J/d ln p':>14s}"
             + ("  FD rel. diff" if "finite_difference" in p else "")]
    for n, g in p["gradient"].items():
        row = f"  {n:{w}s} {p['values'][n]:13.6g} {g:14.6g} {p['elasticity'][n]:14.5f}"
        if "finite_difference" in p:
            row += f"  {p['fd_relative_difference'][n]:12.2e}"
        lines.append(row)
    return "\n".join(lines)


def sensitivity_figure(p: dict):
    """Bar chart of the elasticities d ln J / d ln p of a :func:`run_sensitivity` payload,
    with the finite-difference values as markers when they were computed."""
    import matplotlib.pyplot as plt

    names = list(p["gradient"])
    el = np.array([p["elasticity"][n] for n in names])
    fig, ax = plt.subplots(figsize=(max(4.0, 0.8 * len(names) + 2.0), 3.6), constrained_layout=True)
    x = np.arange(len(names))
    ax.bar(x, el, color=np.where(el >= 0, "C3", "C0"), width=0.6, label="automatic differentiation")
    if "finite_difference" in p:
        fd = [p["values"][n] * p["finite_difference"][n] / p["objective"] for n in names]
        ax.plot(x, fd, "k_", ms=18, mew=2, label="central differences")
        ax.legend(fontsize=8)
    ax.axhline(0.0, color="k", lw=0.7)
    ax.set_xticks(x, names)
    ax.set_ylabel("d ln J / d ln p")
    where = (f"at {p['rpm']['at']:g} rpm" if "at" in p["rpm"] else
             f"{p['rpm']['min']:g}-{p['rpm']['max']:g} rpm")
    branch = "both branches" if p["branch"] == "both" else f"{p['branch']} branch"
    ax.set_title(f"{p['kind']} {where}, {branch}", fontsize=10)
    return fig


def cmd_sensitivity(args) -> int:
    """``jaxgear sensitivity``: print the objective, its gradient and elasticities (``--json``);
    ``--out`` writes them as JSON and a bar chart."""
    payload = run_sensitivity(args)
    lines = [json.dumps(payload) if args.json else text_report(payload)]
    if args.out:
        from ..output import figure_bytes, write_all

        paths = write_all(args.out, {"sensitivity.json": json.dumps(payload, indent=1).encode(),
                                     "sensitivity.png": figure_bytes(sensitivity_figure(payload))})
        if not args.json:
            lines.append("wrote " + ", ".join(paths))
    print("\n".join(lines))
    return 0
