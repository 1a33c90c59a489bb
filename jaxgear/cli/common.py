"""What every command shares: the drivetrain options, building the system, output, exit codes."""

from __future__ import annotations

import argparse
import json
import os
import signal
import time
from pathlib import Path

import numpy as np

from .._errors import ParameterError
from ..io.config_files import graph_as_paper, read_config
from ..io.files import check_out_dir  # noqa: F401  (every command's --out check, from here)
from ..io.overrides import apply_overrides
from ..io.speeds import GRID_TOLERANCE, MAX_SPEEDS, number as _number, parse_rpm  # noqa: F401
from ..model.presets import DAMPING, STEADY_FIGURES, TRANSIENT_FIGURES, paper_train
from .excitation import build_system_with_excitation

ALL_FIGURES = STEADY_FIGURES + TRANSIENT_FIGURES
EXIT_BAD_INPUT = 2
EXIT_SOLVER = 3


class _DampingPreset(argparse.Action):
    """``--damping NAME``, remembering that it was given (``args.damping_given``): a command
    may default ``damping`` to a preset for the paper's tables (transient: its Sec. 4 set),
    while a ``--config`` file keeps its own [damping] unless the option is on the line."""

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, values)
        namespace.damping_given = True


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
    g.add_argument("--damping", choices=sorted(DAMPING), default=None, action=_DampingPreset,
                   help="Rayleigh damping preset: steady (alpha 479, beta 1.4e-7) or transient"
                        " (alpha 10, beta 28e-7), replacing the train's; default: a --config"
                        " file's own [damping], else the paper's steady set (transient: its"
                        " transient set)")
    g.add_argument("--set", dest="overrides", action="append", default=[], metavar="NAME=VALUE",
                   help="override one parameter, SI units (repeatable): a short name (I1, k1, kt,"
                        " ripple, ...) or a dotted name (body.g1.inertia, mesh.m1.kappa.1,"
                        " shaft.driveline.stiffness; `jaxgear config --names` lists them)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.set_defaults(damping_given=False)


def build_system(args, *, ripple=None, ze=None):
    """The drivetrain that the command-line options describe (tables or ``--excitation ltca``)."""
    return build_system_with_excitation(args, _build_tables_system, ripple=ripple, ze=ze)


def is_coupled(system) -> bool:
    """True for a coupled lateral-torsional-axial train (a file with [[rotor]] tables)."""
    from ..model.coupled import CoupledTrain  # lazy: a fast jaxgear --help

    return isinstance(system, CoupledTrain)


#: The commands that run on a coupled train today (docs/coupled.md).
COUPLED_COMMANDS = ("modes", "campbell", "config", "sweep", "simulate", "transient", "orbits", "sensitivity")


def _coupled_system(args, system, *, ripple=None, ze=None):
    """A coupled train, for the commands that take one, with ``--ripple``, ``--ze`` and
    ``--set`` applied (:mod:`jaxgear.model.coupled.paths` names) and checked as the file is;
    options that it does not take yet are refused by name rather than ignored."""
    from ..io.overrides import parse_assignment  # lazy: a fast jaxgear --help
    from ..model.coupled.paths import set_coupled
    from ..model.validation import validate

    command = getattr(args, "command_name", None) or getattr(args, "command", None)
    if command not in COUPLED_COMMANDS:
        raise ParameterError(f"{args.config} is a coupled train (shafts on bearings, [[rotor]] tables):"
                             f" `jaxgear {command or 'this command'}` does not run on the coupled model"
                             f" yet; the coupled model runs: {', '.join(COUPLED_COMMANDS)}"
                             " (docs/coupled.md)")
    for flag, given in (("--damping", damping_asked(args)),
                        ("--excitation ltca", getattr(args, "excitation", "tables") == "ltca"),
                        ("--model", getattr(args, "model", None) not in (None, "nti"))):
        if given:
            raise ParameterError(f"{flag} does not apply to a coupled train yet ({args.config}):"
                                 " edit the file instead (docs/coupled.md)")
    sets = ([f"ripple={ripple}"] if ripple is not None else []) + ([f"ze={ze}"] if ze is not None else [])
    for item in sets + list(getattr(args, "overrides", None) or []):
        name, value = parse_assignment(item)
        system = set_coupled(system, name, value)
    return validate(system)


def _build_tables_system(args, *, ripple=None, ze=None):
    """The drivetrain from the paper's tables or a config file, with the overrides.

    A graph-form file gives a :class:`GearTrain`; ``--set`` then takes its dotted names
    (and the short names that resolve on it), through the same checks as the file.
    """
    if args.config is not None:
        if args.train is not None or args.torque is not None:
            raise ParameterError("--config replaces --train/--torque: give one or the other")
        system = read_config(args.config)
        if is_coupled(system):
            return _coupled_system(args, system, ripple=ripple, ze=ze)
        if damping_asked(args):                 # a preset only when asked: else the file's own
            system = _with_damping(system, args.damping)
    else:
        system = paper_train(args.train or "A", 200.0 if args.torque is None else args.torque,
                             damping=args.damping or "steady")
    sets = []
    if ripple is not None:
        sets.append(f"ripple={ripple}")
    if ze is not None:
        sets.append(f"ze={ze}")
    system = apply_overrides(system, sets + list(args.overrides))
    if getattr(args, "excitation", "tables") == "ltca":
        # the contact model builds the paper's Drivetrain: a graph that is one goes back
        # (unless its meshes carry their own [mesh.tooth] tables, which then apply)
        paper = graph_as_paper(system)
        own = any(getattr(m, "tooth", None) is not None for m in getattr(system, "meshes", ()))
        system = system if paper is None or own else paper
    return system


def damping_asked(args) -> bool:
    """Whether ``--damping`` was on the command line (not a command's default preset, such as
    transient's): only then does a preset replace a ``--config`` file's own [damping]."""
    if getattr(args, "damping", None) is None:
        return False
    return getattr(args, "damping_given", True)


def _with_damping(system, name):
    alpha, beta = DAMPING[name]
    return apply_overrides(system, [f"alpha={alpha}", f"beta={beta}"])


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


#: ``help`` of ``--ripple`` and ``--ze``: a file's values are the default, as for every parameter.
RIPPLE_HELP = "ripple ratio That = Ta/Tbar, dimensionless (default: the train's; 0 for the paper's train)"
ZE_HELP = ("ripple order Ze, ripple cycles per motor revolution (default: the train's; 12 for the"
           " paper's train)")

#: The model names of every command's ``--model``: NTI (time-invariant mesh stiffness) and NTV
#: (time-varying) are the drive-mode model (balanced load, docs/model.md 5), 3dof the general
#: one (shafts to ground carry the load, docs/model.md 3). The linear analyses (modes,
#: campbell, sweep --method linear) use the mean stiffness, so nti and ntv linearise alike.
MODEL_NAMES = ("nti", "ntv", "3dof")
#: Names older versions took, and the name that replaces each.
RENAMED_MODELS = {"2dof": "nti", "drive": "nti", "general": "3dof"}
MODEL_METAVAR = "{nti,ntv,3dof}"
#: ``help`` of ``--model`` on the linear analyses (modes, campbell).
LINEAR_MODEL_HELP = ("nti or ntv: the drive-mode linearisation (balanced load on the [load] body; both"
                     " take the mean mesh stiffness); 3dof: the general one (shafts to ground carry the"
                     " load); default: the drive-mode model when the train has a [load] body")


def check_model_name(value, option: str = "--model"):
    """``value`` if it is one of :data:`MODEL_NAMES` (or None); else ParameterError saying
    which name to use (``--model 2dof`` -> nti)."""
    if value is None or value in MODEL_NAMES:
        return value
    new = RENAMED_MODELS.get(str(value).strip().lower())
    if new is not None:
        what = ("the drive-mode model is nti (or ntv, time-varying stiffness)" if new == "nti"
                else "the general model is 3dof")
        raise ParameterError(f"{option} {value}: an old name; {what} on every command: use {option} {new}")
    raise ParameterError(f"{option} {value!r}: choose nti, ntv (drive-mode model) or 3dof (general model)")


def linear_dof(model):
    """The load model of a linear analysis for a ``--model`` name: 2 (drive-mode) for nti/ntv,
    3 (general) for 3dof, None (the train's: drive-mode when it has a load body) for None."""
    return {None: None, "nti": 2, "ntv": 2, "3dof": 3}[check_model_name(model)]


def add_model_option(c, default=None, help=None):
    """``--model nti|ntv|3dof``, checked by :func:`check_model_name` (one line naming the option)."""
    c.add_argument("--model", default=default, metavar=MODEL_METAVAR,
                   help=help or ("nti or ntv: the drive-mode model (balanced load), time-invariant or"
                                 " time-varying mesh stiffness; 3dof: the general model (shafts to"
                                 f" ground carry the load); default {default}"))


def _model_options(c, default_model):
    """Options shared by the commands that integrate a model at a speed."""
    c.add_argument("--ripple", type=float, default=None, help=RIPPLE_HELP)
    c.add_argument("--ze", type=float, default=None, help=ZE_HELP)
    add_model_option(c, default_model)
    c.add_argument("--backlash", choices=["exact", "smooth"], default="exact")
    c.add_argument("--width", type=float, default=None,
                   help="smoothing width of --backlash smooth (m, default 0.25e-6)")
    c.add_argument("--damping-in-backlash", action="store_true",
                   help="keep the mesh damper on inside the backlash (default: contact only)")


# ---- test hook ---------------------------------------------------------------------------
#: Test hook, for the test suite only: when this environment variable names a file, a
#: command appends one line ``POINT`` to it when its run reaches a known point
#: (:func:`reached`): ``simulate`` just before the integration starts, ``sweep`` after its
#: first compiled chunk of speeds (both lanes running). A test then sends SIGINT at a
#: known point of the run instead of racing a clock. Unset (the default) it costs one
#: environment lookup and changes nothing.
TEST_READY_ENV = "JAXGEAR_TEST_READY"
#: With the hook set, hold the run this many seconds at the point, SIGINT blocked in the
#: thread that runs the command, as in a long XLA call (which returns to Python only when
#: done): Ctrl-C must still be answered at once, by the main thread (:func:`jaxgear.cli.main`).
TEST_HOLD_ENV = "JAXGEAR_TEST_HOLD_S"


def reached(point: str) -> None:
    """Record that the run reached ``point``, then hold it (see :data:`TEST_READY_ENV`,
    :data:`TEST_HOLD_ENV`); no-op when the hook is unset."""
    path = os.environ.get(TEST_READY_ENV)
    if not path:
        return
    with open(path, "a") as f:
        f.write(point + "\n")
    hold = float(os.environ.get(TEST_HOLD_ENV) or 0.0)
    if hold > 0:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            time.sleep(hold)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)


def progress_reaching(progress, point: str):
    """``progress`` (a callback ``(done, total)`` or None) that also calls :func:`reached`
    with ``point`` after its first report, when the test hook is set."""
    if not os.environ.get(TEST_READY_ENV):
        return progress
    fired = []

    def report(done, total):
        if progress is not None:
            progress(done, total)
        if not fired:
            fired.append(True)
            reached(point)

    return report


# ---- speed ranges --------------------------------------------------------------------
# one parser for every command and the study spec: jaxgear/io/speeds.py
RPM_OPTIONS = ("--rpm", "--range")


def join_negative_values(argv, options=RPM_OPTIONS) -> list:
    """``["--rpm", "-4000:-2000:100"]`` to ``["--rpm=-4000:-2000:100"]``.

    argparse takes a value that starts with "-" and is not a plain negative number
    for an option; joined, it reaches :func:`parse_rpm`, which says what is wrong (one
    line naming the option, not argparse's usage). A value starting with "--" stays an
    option (``--rpm --json`` is a missing value).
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
    """A value that argparse would take for an option: "-4000", "-inf", "-x", "-" (not "--...")."""
    return value.startswith("-") and not value.startswith("--")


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
    """What gives the mesh excitations: ``"excitation: the paper's tables"``, ``"excitation:
    the file's mesh series"`` (``--config``) or ``"excitation: LTCA (tooth contact model, tangent)"``."""
    if getattr(args, "excitation", "tables") == "ltca":
        return f"excitation: LTCA (tooth contact model, {getattr(args, 'ltca_definition', None) or 'tangent'})"
    if getattr(args, "config", None) is not None:
        return "excitation: the file's mesh series"
    return "excitation: the paper's tables"
