"""What every command shares: the drivetrain options, building the system, output, exit codes."""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path

import numpy as np

from .. import config as cfg
from .._errors import ParameterError
from ..model.presets import DAMPING, paper_train

STEADY_FIGURES = ("fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10", "fig11",
                  "fig12")
TRANSIENT_FIGURES = ("fig13", "fig14", "fig15")
ALL_FIGURES = STEADY_FIGURES + TRANSIENT_FIGURES
EXIT_BAD_INPUT = 2
EXIT_SOLVER = 3


def _common(parser: argparse.ArgumentParser) -> None:
    g = parser.add_argument_group("drivetrain")
    g.add_argument("--train", choices=["A", "B", "C"], default=None,
                   help="gear train of the paper's Table 3 (default A)")
    g.add_argument("--torque", type=float, default=None,
                   help="mean motor torque in N m: 70 or 200 for A, 200 for B, C (default 200)")
    g.add_argument("--config", metavar="FILE", default=None,
                   help="TOML drivetrain file instead of --train/--torque: the paper's form or a"
                        " gear-train graph ([[body]], [[mesh]], [[shaft]], [[planetary]]), e.g. from"
                        " `jaxgear config` or `jaxgear config --example NAME`")
    g.add_argument("--damping", choices=sorted(DAMPING), default=None,
                   help="Rayleigh damping set: steady (alpha 479, beta 1.4e-7) or transient"
                        " (alpha 10, beta 28e-7); default steady, or the file's")
    g.add_argument("--set", dest="overrides", action="append", default=[], metavar="NAME=VALUE",
                   help="override one parameter, SI units (repeatable): a short name (I1, k1, kt,"
                        " ripple, ...) or a dotted name (body.g1.inertia, mesh.m1.kappa.1,"
                        " shaft.driveline.stiffness; `jaxgear config --names` lists them)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def build_system(args, *, ripple=None, ze=None):
    """The drivetrain that the command-line options describe (tables or ``--excitation ltca``)."""
    from .ltca import build_system_with_excitation

    return build_system_with_excitation(args, _build_tables_system, ripple=ripple, ze=ze)


def _build_tables_system(args, *, ripple=None, ze=None):
    """The drivetrain from the paper's tables or a config file, with the overrides.

    A graph-form file gives a :class:`GearTrain`; ``--set`` then takes its dotted names
    (and the short names that resolve on it), through the same checks as the file.
    """
    if args.config is not None:
        if args.train is not None or args.torque is not None:
            raise ParameterError("--config replaces --train/--torque: give one or the other")
        system = cfg.read_config(args.config)
        if args.damping is not None:
            system = _with_damping(system, args.damping)
    else:
        system = paper_train(args.train or "A", 200.0 if args.torque is None else args.torque,
                             damping=args.damping or "steady")
    sets = []
    if ripple is not None:
        sets.append(f"ripple={ripple}")
    if ze is not None:
        sets.append(f"ze={ze}")
    system = cfg.apply_overrides(system, sets + list(args.overrides))
    if getattr(args, "excitation", "tables") == "ltca":
        # the contact model builds the paper's Drivetrain: a graph that is one goes back
        # (unless its meshes carry their own [mesh.tooth] tables, which then apply)
        paper = cfg.graph_as_paper(system)
        own = any(getattr(m, "tooth", None) is not None for m in getattr(system, "meshes", ()))
        system = system if paper is None or own else paper
    return system


def _with_damping(system, name):
    alpha, beta = DAMPING[name]
    return cfg.apply_overrides(system, [f"alpha={alpha}", f"beta={beta}"])


def with_ltca_report(args, payload):
    """``payload`` with key ``ltca`` (the contact model's split, face model and each mesh's
    stiffness scale and calibration) when the command ran with ``--excitation ltca``."""
    report = getattr(args, "ltca_report", None)
    if report is not None and isinstance(payload, dict):
        return {**payload, "ltca": report}
    return payload


def _emit(args, payload: dict, text: str) -> None:
    payload = with_ltca_report(args, payload)
    if args.json:
        print(json.dumps(payload))
    else:
        print(text)


def _model_options(c, default_model):
    """Options shared by the commands that integrate a model at a speed."""
    c.add_argument("--ripple", type=float, default=None, help="ripple ratio That = Ta/Tbar, dimensionless (default 0)")
    c.add_argument("--ze", type=float, default=None, help="ripple order Ze, ripple cycles per motor revolution (default 12)")
    c.add_argument("--model", choices=["nti", "ntv", "3dof"], default=default_model)
    c.add_argument("--backlash", choices=["exact", "smooth"], default="exact")
    c.add_argument("--width", type=float, default=None,
                   help="smoothing width of --backlash smooth (m, default 0.25e-6)")
    c.add_argument("--damping-in-backlash", action="store_true",
                   help="keep the mesh damper on inside the backlash (default: contact only)")


# ---- output folders ------------------------------------------------------------------
def check_out_dir(path) -> None:
    """Raise ParameterError unless ``path`` is, or can be made, a writable folder.

    Called before the computation (by :func:`jaxgear.cli.main` for every command with
    ``--out``, and again by each command), so that a bad ``--out`` costs nothing and
    writes nothing.
    """
    if path is None:
        return
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ParameterError(f"--out {path}: exists and is not a directory")
    q = p
    while not q.exists():                       # the first existing ancestor
        if q.parent == q:
            break
        q = q.parent
    if q.exists() and not q.is_dir():
        raise ParameterError(f"--out {path}: {q} is a file, so the directory cannot be made")
    if q.exists() and not os.access(q, os.W_OK | os.X_OK):
        raise ParameterError(f"--out {path}: {q} is not writable")


# ---- speed ranges --------------------------------------------------------------------
# one parser for every command and the study spec: jaxgear/speeds.py
from ..speeds import GRID_TOLERANCE, MAX_SPEEDS, number as _number, parse_rpm  # noqa: E402,F401

RPM_OPTIONS = ("--rpm", "--range")


def join_negative_values(argv, options=RPM_OPTIONS) -> list:
    """``["--rpm", "-4000:-2000:100"]`` to ``["--rpm=-4000:-2000:100"]``.

    argparse takes a value that starts with "-" and is not a plain negative number
    for an option; joined, it reaches :func:`parse_rpm`, which says what is wrong.
    """
    argv = list(argv)
    out, i = [], 0
    while i < len(argv):
        a = argv[i]
        if a in options and i + 1 < len(argv) and _looks_negative(argv[i + 1]):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def _looks_negative(value: str) -> bool:
    return len(value) > 1 and value[0] == "-" and (value[1].isdigit() or value[1] in ".:,")


# ---- labels for titles and headers ---------------------------------------------------------
def train_label(args, system=None) -> str:
    """``"train A, 200 N m"`` or ``"config mine.toml"``: what the drivetrain options name."""
    if getattr(args, "config", None) is not None:
        label = f"config {Path(args.config).name}"
    else:
        torque = 200.0 if getattr(args, "torque", None) is None else args.torque
        label = f"train {getattr(args, 'train', None) or 'A'}, {torque:g} N m"
    if getattr(args, "overrides", None):
        label += " (with --set " + ", ".join(args.overrides) + ")"
    return label


def backlash_label(model) -> str:
    """``"exact backlash"`` or ``"smooth backlash (width 0.25 um)"`` of a model."""
    width = getattr(model.backlash, "width", None)
    if width is None:
        return "exact backlash"
    return f"smooth backlash (width {float(np.asarray(width)) * 1e6:g} um)"


def excitation_label(args) -> str:
    """``"excitation: the paper's tables"`` or ``"excitation: LTCA (tooth contact model, tangent)"``."""
    if getattr(args, "excitation", "tables") == "ltca":
        return f"excitation: LTCA (tooth contact model, {getattr(args, 'ltca_definition', None) or 'tangent'})"
    return "excitation: the paper's tables"
