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
from .._progress import progress_bar
from ..model.graph import GearTrain
from ..output import figure_bytes, write_all
from ..speeds import parse_speed
from . import common as cli
from .common import RIPPLE_HELP, ZE_HELP, add_model_option, check_out_dir, with_ltca_report
from .contact_options import modifications_from_args, solver_from_args

#: The finite-difference reference of a parameter is negligible, and the AD/FD comparison
#: absolute, where its elasticity is below this: ``|p dJ/dp| <= FD_NEGLIGIBLE |J|``
#: (or dJ/dp = 0 exactly when p = 0). Central differences at h = 1e-4 |p| carry a
#: rounding error near 1e-12 in that measure, so a relative difference there is noise
#: (e.g. dJ/db1 = 0 for a mesh that never leaves contact).
FD_NEGLIGIBLE = 1e-6

OBJECTIVE_HELP = ("rms (one speed: --at, or a single --rpm), band-rms (mean over the speeds),"
                  " band-peak (smooth max over the speeds), force-peak (smooth peak of |F_j|/Fbar_j);"
                  " a coupled train (--config with [[rotor]]): these of any reported row (--coordinate:"
                  " a mesh's deflection in m or a bearing's force in x, y, z in N), or bearing-force"
                  " (the linear response's band-mean radial mean-square force at --bearing, N^2)")


def add_sensitivity_command(subparsers, common) -> argparse.ArgumentParser:
    """Add ``sensitivity`` to ``subparsers``; ``common(parser)`` adds the drivetrain options."""
    c = subparsers.add_parser(
        "sensitivity", help="exact derivatives of a steady-state objective with respect to the design",
        description="Objective over the steady response (smoothed backlash, continuation start"
                    " states) and its derivatives by automatic differentiation, with the"
                    " elasticities d ln J / d ln p. SI units.")
    common(c)
    c.add_argument("--ripple", type=float, default=None, help=RIPPLE_HELP)
    c.add_argument("--ze", type=float, default=None, help=ZE_HELP)
    c.add_argument("--rpm", default="5000:9000:100",
                   help="speeds in rev/min, each > 0: start:stop:step (stop included, on the grid"
                        " start + k step) or a comma list")
    c.add_argument("--at", default=None,
                   help="for --objective rms: the speed (rev/min) on the --rpm sweep's branch")
    c.add_argument("--objective", default="band-rms", help=OBJECTIVE_HELP)
    c.add_argument("--wrt", default="I1,I23,I4,ze,ripple",
                   help="comma list of parameters: I1, I23, I4, ze, ripple, ripple_phase, b1, b2,"
                        " alpha, beta, k1, k2, kt (3dof), crown (default I1,I23,I4,ze,ripple);"
                        " with --excitation ltca also profile_crown1/2, lead_crown1/2,"
                        " tip_relief1/2 (m) in place of k1, k2, crown")
    c.add_argument("--bearing", default=None,
                   help="coupled trains, --objective bearing-force: the bearing whose band-mean radial"
                        " mean-square force (N^2) is J (default: every bearing's, summed)")
    c.add_argument("--coordinate", type=int, default=1,
                   help="q_j of the rms objectives, or mesh j of force-peak (1 or 2; 3 = xi in 3dof);"
                        " a coupled train: the row of the rms objectives (1..meshes: their deflections,"
                        " then each bearing's force in x, y, z, in the order of the file; a bad one"
                        " lists them) or mesh j of force-peak")
    c.add_argument("--branch", choices=["up", "down", "both", "equilibrium"], default="up",
                   help="start states: continuation sweep up (lower branch), down (upper), both,"
                        " or every speed from the static equilibrium (default up)")
    add_model_option(c, "nti")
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
                   help="also compute central finite differences and their difference from the"
                        " exact derivative: relative, or absolute (J's unit per SI unit of p)"
                        f" where the reference is negligible (|p dJ/dp| <= {FD_NEGLIGIBLE:g} |J|)")
    c.add_argument("--out", metavar="DIR",
                   help="write sensitivity.json and sensitivity.png (elasticities as bars) here")
    c.set_defaults(func=cmd_sensitivity)
    return c


def _build(args, system):
    from ..analysis.design import check_names, get_params  # lazy: a fast jaxgear --help
    from ..model.equations import make_model  # lazy: a fast jaxgear --help
    from ..analysis.sensitivity import (  # lazy: a fast jaxgear --help
        GRADIENT_STEPS_PER_CYCLE, GRADIENT_WIDTH, gradient_windows, make_objective)

    rpm = cli.parse_rpm(args.rpm)
    coupled = cli.is_coupled(system)
    if args.bearing is not None:
        raise ParameterError(f"--bearing {args.bearing}: names a bearing of a coupled train for --objective"
                             " bearing-force" + ("; the nonlinear objectives take a bearing's row by"
                                                 " --coordinate" if coupled else
                                                 " (a --config file with [[rotor]] and [[bearing]]"
                                                 " tables); this train is torsional"))
    design = None
    if coupled:
        from ..analysis.coupled_sensitivity import CoupledDesign  # lazy: a fast jaxgear --help

        if getattr(args, "excitation", "tables") != "tables":
            raise ParameterError(f"--excitation {args.excitation}: a coupled train runs its meshes' tables")
        design = CoupledDesign()
        names = design.check(args.wrt)
        for n in names:
            design.get(system, n)      # unknown names refused, with a did-you-mean, before any run
    elif getattr(args, "excitation", "tables") != "tables":
        from ..analysis.design import ContactDesign, GraphContactDesign  # lazy: a fast jaxgear --help

        solver = solver_from_args(args)
        if isinstance(system, GearTrain):       # every mesh from its [mesh.tooth] table
            design = GraphContactDesign(args.ltca_mods, args.ltca_pairs, **solver)
        else:
            train = getattr(args, "train", None) if getattr(args, "config", None) is None else None
            design = ContactDesign(modifications_from_args(args, train), pairs=args.ltca_pairs,
                                   **solver)
        names = design.check(args.wrt)
        for n in names:
            design.get(system, n)
    else:
        from ..analysis.design import is_modification  # lazy: a fast jaxgear --help

        contact = [n.strip() for n in args.wrt.split(",") if is_modification(n.strip())]
        if contact:
            raise ParameterError(f"--wrt {contact[0]}: the tooth modifications are parameters of the"
                                 " contact model: add --excitation ltca")
        names = check_names(args.wrt)
        get_params(system, names)      # refuses e.g. crown off the family before any run
    if coupled:
        rows = system.mesh_names if args.objective == "force-peak" else system.coordinate_names()
        if not 1 <= args.coordinate <= len(rows):
            listed = ", ".join(f"{i + 1} {r}" for i, r in enumerate(rows))
            raise ParameterError(f"--coordinate {args.coordinate}: choose a row of {system.name} 1..{len(rows)}"
                                 f" ({listed})")
    else:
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
    at = None if args.at is None else parse_speed(args.at, "--at")
    if args.objective == "rms" and at is None:
        if rpm.size != 1:
            raise ParameterError(f"--objective rms is at one speed: give --at RPM or a single --rpm"
                                 f" (got {rpm.size} speeds)")
        at = float(rpm[0])
    if at is not None and args.objective != "rms":
        raise ParameterError(f"--at {at!r}: only --objective rms is at one speed")
    if args.check_fd:                   # a step a modification cannot take: refused before any run
        from ..analysis.sensitivity import check_finite_difference_steps  # lazy: a fast jaxgear --help

        check_finite_difference_steps(system, names, design=design)
    windows = gradient_windows(system, rpm, steps_per_cycle=spc, measure_revs=args.measure_revs)
    progress = None if args.branch == "equilibrium" else progress_bar(f"start states ({args.branch})", unit=" speeds")
    objective = make_objective(args.objective, system, model, rpm, coordinate=args.coordinate - 1,
                               branch=args.branch, at=at, windows=windows, progress=progress)
    return system, model, objective, names, rpm, design


def _status(text: str) -> None:
    """One line of progress on a terminal's stderr (nothing when stderr is not a terminal)."""
    if sys.stderr.isatty():
        print(text, file=sys.stderr, flush=True)


def run_sensitivity(args) -> dict:
    """The payload of ``jaxgear sensitivity`` (a dict ready for JSON)."""
    from ..analysis.design import get_param  # lazy: a fast jaxgear --help
    from ..analysis.sensitivity import (  # lazy: a fast jaxgear --help
        elasticities, exact_is_smooth, finite_differences, value_and_gradient)

    cli.parse_rpm(args.rpm)                # a bad --rpm is refused before any work
    system = cli.build_system(args, ripple=args.ripple, ze=args.ze)
    if cli.is_coupled(system) and args.objective == "bearing-force":
        return _coupled_sensitivity(args, system)
    if args.objective == "bearing-force":
        raise ParameterError("--objective bearing-force: the linear response's bearing force is an"
                             " objective of a coupled train (a --config file with [[rotor]] tables)")
    system, model, objective, names, rpm, design = _build(args, system)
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
        "parameter_units": {n: parameter_unit(n, system) for n in names},
        "values": {n: float(np.asarray(get_param(system, n) if design is None else design.get(system, n)))
                   for n in names},
        "rpm": {"min": float(rpm.min()), "max": float(rpm.max()), "count": int(rpm.size),
                **({"at": float(objective.starts.rpm[0])} if args.objective == "rms" else {})},
        **({"coordinate_name": (system.mesh_names if args.objective == "force-peak"
                                else system.coordinate_names())[args.coordinate - 1]}
           if cli.is_coupled(system) else {}),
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
        payload.update(fd_comparison(value, grad, fd, payload["values"]))
    return payload


def _coupled_sensitivity(args, system) -> dict:
    """``jaxgear sensitivity`` on a coupled train: the payload of the torsional command
    (objective, gradient, elasticities, units, values, ``--check-fd``) for the linear
    response's bearing-force objective (:mod:`jaxgear.analysis.coupled_sensitivity`)."""
    from ..analysis.coupled_sensitivity import (  # lazy: the analyses load when the command runs
        bearing_force_objective, coupled_finite_differences, coupled_unit, coupled_value_and_gradient,
        coupled_values)

    for flag, given in (("--at", args.at is not None), ("--backlash exact", args.backlash == "exact"),
                        ("--mode forward", args.mode == "forward"), ("--width", args.width is not None),
                        ("--steps-per-cycle", args.steps_per_cycle is not None)):
        if given:
            raise ParameterError(f"{flag}: does not apply to the coupled bearing-force objective (the linear"
                                 " response, reverse mode)")
    rpm = cli.parse_rpm(args.rpm)
    names = [n.strip() for n in str(args.wrt).split(",") if n.strip()]
    if not names:
        raise ParameterError(f"--wrt {args.wrt!r}: name at least one parameter (jaxgear config --names)")
    objective = bearing_force_objective(system, rpm, args.bearing)
    values = coupled_values(system, names)
    value, grad = coupled_value_and_gradient(objective, system, names)
    payload = {
        "objective": value, "gradient": grad,
        "elasticity": {n: (values[n] * g / value if value else 0.0) for n, g in grad.items()},
        "unit": "N^2", "kind": "bearing-force", "bearing": args.bearing or "all",
        "parameter_units": {n: coupled_unit(n) for n in names}, "values": values,
        "rpm": {"min": float(rpm.min()), "max": float(rpm.max()), "count": int(rpm.size)},
        "branch": "linear", "model": "coupled linear response (every mesh in contact at kbar)",
        "mode": "reverse", "separation": False, "windows": "frequency domain (no time windows)",
    }
    if args.check_fd:
        fd = coupled_finite_differences(objective, system, names)
        payload["finite_difference"] = fd
        payload.update(fd_comparison(value, grad, fd, values))
    return payload


def parameter_unit(name: str, system=None) -> str:
    """SI unit of a ``--wrt`` parameter ("-" if none): the design table's, the
    modifications' (m), or a dotted graph name's on ``system`` (the unit
    ``jaxgear config --names`` lists, :func:`jaxgear.model.paths.parameter_names`)."""
    if cli.is_coupled(system):
        from ..analysis.coupled_sensitivity import coupled_unit  # lazy: a fast jaxgear --help

        return coupled_unit(name)
    from ..analysis.design import PARAMETERS, is_modification  # lazy: a fast jaxgear --help

    if name in PARAMETERS:
        return PARAMETERS[name].unit
    if is_modification(name):
        return "m"
    if system is not None:
        from ..model.paths import parameter_names, resolve_name  # lazy: a fast jaxgear --help

        try:
            return parameter_names(system)[resolve_name(system, name)][0]
        except (ParameterError, KeyError, TypeError):
            pass
    return "SI"                 # a name no table knows (none of the design's names)


def fd_negligible(value: float, fd: float, p: float) -> bool:
    """Whether the finite difference ``fd`` = dJ/dp is negligible at J = ``value``, p = ``p``
    (see :data:`FD_NEGLIGIBLE`)."""
    if p == 0.0 or value == 0.0:
        return fd == 0.0
    return abs(p * fd) <= FD_NEGLIGIBLE * abs(value)


def fd_comparison(value: float, grad: dict, fd: dict, values: dict) -> dict:
    """JSON keys of the AD/FD comparison.

    ``fd_absolute_difference``: |AD - FD| per parameter (J's unit per SI unit of p);
    ``fd_relative_difference``: |AD - FD| / |FD|, null where the reference is negligible;
    ``fd_difference_kind``: "rel" or "abs", the one to read.
    """
    neg = {n: fd_negligible(value, fd[n], values[n]) for n in grad}
    return {"fd_absolute_difference": {n: abs(grad[n] - fd[n]) for n in grad},
            "fd_relative_difference": {n: None if neg[n] else abs(grad[n] - fd[n]) / abs(fd[n])
                                       for n in grad},
            "fd_difference_kind": {n: "abs" if neg[n] else "rel" for n in grad}}


def text_report(p: dict) -> str:
    """Plain-text form of a :func:`run_sensitivity` payload.

    J and dJ/dp are in SI units: J in the objective's unit (m for the rms objectives,
    also shown in um), dJ/dp in J's unit per unit of p (the row's unit column).
    """
    unit = p["unit"]
    shown = f"{p['objective']:.6g} {unit}" + (f" ({p['objective'] * 1e6:.6g} um)" if unit == "m" else "")
    where = (f"at {p['rpm']['at']:g} rpm" if "at" in p["rpm"] else
             f"over {p['rpm']['min']:g}-{p['rpm']['max']:g} rpm ({p['rpm']['count']} speeds)")
    w = max([13] + [len(n) for n in p["gradient"]])
    units = p.get("parameter_units", {})
    uw = max([6] + [len(units.get(n, "-")) for n in p["gradient"]])
    dj = f"dJ/dp ({unit}/unit)"
    fd = "finite_difference" in p
    lines = [f"{p['kind']} {where}, {p['branch']} branch, {p['model']}, {p['mode']} mode:"
             f" J = {shown}" + ("; a mesh separates" if p["separation"] else "; no mesh separates"),
             f"  windows: {p['windows']}",
             f"  {'parameter':{w}s} {'unit':{uw}s} {'value':>13s} {dj:>17s} {'d ln J/d ln p':>14s}"
             + ("  FD difference" if fd else "")]
    for n, g in p["gradient"].items():
        row = (f"  {n:{w}s} {units.get(n, '-'):{uw}s} {p['values'][n]:13.6g} {g:17.6g}"
               f" {p['elasticity'][n]:14.5f}")
        if fd:
            kind = p["fd_difference_kind"][n]
            diff = p["fd_relative_difference"][n] if kind == "rel" else p["fd_absolute_difference"][n]
            row += f"  {diff:9.2e} {kind}"
        lines.append(row)
    if fd:
        lines.append(f"  FD difference: rel = |AD - FD| / |FD|; abs = |AD - FD| ({unit}/unit) where FD is"
                     f" negligible (|p FD| <= {FD_NEGLIGIBLE:g} |J|)")
    return "\n".join(lines)


def sensitivity_figure(p: dict):
    """The bar chart of a :func:`run_sensitivity` payload (:func:`jaxgear.plotting.sensitivity_figure`)."""
    from ..plotting import sensitivity_figure as figure  # lazy: matplotlib

    return figure(p)


def cmd_sensitivity(args) -> int:
    """``jaxgear sensitivity``: print the objective, its gradient and elasticities (``--json``);
    ``--out`` writes them as JSON and a bar chart."""
    check_out_dir(args.out)

    payload = with_ltca_report(args, run_sensitivity(args))
    lines = [json.dumps(payload) if args.json else text_report(payload)]
    if args.out:
        paths = write_all(args.out, {"sensitivity.json": json.dumps(payload, indent=1).encode(),
                                     "sensitivity.png": figure_bytes(sensitivity_figure(payload))})
        if not args.json:
            lines.append("wrote " + ", ".join(paths))
    print("\n".join(lines))
    return 0
