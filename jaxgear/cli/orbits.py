"""Command-line pieces of the periodic-orbit continuation: ``jaxgear orbits``.

``jaxgear/cli/app.py`` wires them in:

* :func:`add_orbits_command` adds ``jaxgear orbits`` to the subparsers;
* :func:`cmd_orbits` runs it: the first periodic orbit at the start of the range (multiple
  shooting or harmonic balance), pseudo-arclength continuation across the range through
  the folds, and where that branch ends at a limit the other branches of the band
  (:func:`jaxgear.analysis.response.frequency_response`), their stability and bifurcations; ``--fold-gradient`` and ``--fold-curve``
  (:mod:`jaxgear.analysis.folds`); ``--json``; ``--out DIR`` (orbits.json, branch.csv,
  branch.png, multipliers.png and, with ``--fold-curve``, fold_curve.png).

Every option is checked before any computation: a bad one names the option and its
value (exit status 2) and nothing is written.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from .. import speeds
from .._errors import ParameterError, SolverError
from .._progress import ProgressBar, is_terminal, progress_bar
from .._runtime import compile_seconds
from ..io.output import write_all
from . import common as cli
from .common import _model_options
from .orbits_output import (EXCITATION_CHOICES, EXCITATION_TEXT, _num, branch_columns,  # noqa: F401  (importable from here)
                            orbits_payload, output_files, summary_lines)

#: Default number of steps of a --fold-curve range.
FOLD_CURVE_STEPS = 12
#: Most parameter values one --fold-curve may hold.
MAX_FOLD_CURVE_VALUES = 1000
#: Parameters that move the ripple, meaningless with --excitation mesh.
RIPPLE_PARAMETERS = ("ripple", "ripple_phase", "ze", "motor.ze")

DESCRIPTION = """\
Periodic orbits of the gear train continued across a parameter range: the first orbit at
the start of the range (multiple shooting on the sweep's RK4 map, or harmonic balance),
then pseudo-arclength continuation through the folds, so that the unstable middle branch
of a jump region is traced too. Every point's stability comes from its Floquet
multipliers (stable: every |mu| < 1); folds, period doublings and Neimark-Sacker points
are detected and refined on the branch.

  jaxgear orbits --train A --torque 200 --ripple 0.3 --ze 12 --rpm 6900:7200 \\
      --excitation ripple --backlash smooth --fold-gradient I1,I23,ze --out orbits/

--rpm A:B continues in the speed from A towards B (rev/min; A > B runs down). With
--continue-in NAME (a design parameter: ripple, torque, ze, I1, ... or a dotted name of
`jaxgear config --names`) the range is --range A:B in the parameter's SI unit and --rpm is
one speed. --excitation ripple sets the mesh TE harmonics to zero (a period of one ripple
cycle, fast; the paper's Fig. 2 S-curve with its folds is traced so, see docs/model.md 10).

Where the branch from A ends at a limit instead of crossing the range (with the paper's TE
tables the 20.5-revolution branches turn vertical at one speed, a canard-like family), the
branch from B is traced back too, and the unstable middle branch between the two limits
(started by a homotopy from the ripple-only orbit; --no-middle skips it). That takes
minutes: each point is a 20.5-revolution orbit.

--json prints {"branch": {"label", "end", "rpm": [...], "rms_um": [[...] per point],
"stable": [...], "multipliers": [[[re, im], ...] per point]}, "branches": [every branch,
the same fields], "bifurcations": [{"type", "rpm", "rms_um", "branch"}; a "grazing" (shooting:
the orbit's lowest or highest q - e touches a backlash boundary) adds "mesh", "flank" (drive
or back) and "extreme" (min or max)], "notes": [...],
"fold_gradient": [{"rpm", "gradient": {NAME: d rpm / d NAME}}] (with --fold-gradient),
"fold_curve": {"parameter", "values", "folds_rpm", "cusp"} (with --fold-curve),
"timing_s": {"total", "compile"}}: "branch" is the first branch (from A), each in the order
traced; "end" is "range" (it left the range) or "limit" (a bifurcation of type "limit" marks
where); rms of every coordinate (mesh deflections um, shaft twists urad), numbers in SI
except rpm and um. A coupled train (--config with [[rotor]] tables, continued in rpm) adds
per branch "bearing_force_rms_n": {BEARING: [[x per point], [y ...], [z ...]]} (N), as
the sweep does. Continuing in another parameter, its name replaces the key "rpm" in the
branches, "bifurcations" and "fold_gradient". A fold speed that no longer exists on the fold
curve is null."""


def add_orbits_command(subparsers, common) -> argparse.ArgumentParser:
    """Add ``orbits`` to ``subparsers``; ``common(parser)`` adds the drivetrain options."""
    c = subparsers.add_parser(
        "orbits", help="periodic orbits continued over speed or a parameter: stability, folds,"
                       " bifurcations (shooting or harmonic balance)",
        description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter)
    common(c)
    _model_options(c, default_model="nti")
    c.add_argument("--rpm", required=True, metavar="A:B | RPM",
                   help="speed range A:B (rev/min, from A towards B) when continuing in rpm;"
                        " one speed with --continue-in NAME")
    c.add_argument("--method", choices=["shooting", "hbm"], default="shooting",
                   help="shooting: multiple shooting on the sweep's RK4 map (default); hbm:"
                        " harmonic balance (AFT)")
    c.add_argument("--excitation", choices=EXCITATION_CHOICES, default="all",
                   help="all: ripple and mesh tables (default); ripple: the motor ripple alone (mesh"
                        " TE harmonics zero, as for the Fig. 2 S-curve); mesh: the mesh tables alone")
    c.add_argument("--continue-in", dest="continue_in", default="rpm", metavar="NAME",
                   help="the continuation parameter: rpm (default), ripple, torque, ze, I1, ... or a"
                        " dotted name; not rpm: give --range, and --rpm is one speed; the JSON then"
                        " uses NAME instead of the key rpm")
    c.add_argument("--range", dest="range", default=None, metavar="A:B",
                   help="range of the --continue-in parameter (SI units, from A towards B); a"
                        " negative start as --range=-200:-100")
    c.add_argument("--fold-curve", dest="fold_curve", default=None, metavar="NAME:A:B[:STEP]",
                   help="trace every fold of the branch over parameter NAME from A to B (SI units;"
                        f" default step (B - A)/{FOLD_CURVE_STEPS}, B included) and find the cusp where"
                        " two folds meet (continuing in rpm only)")
    c.add_argument("--fold-gradient", dest="fold_gradient", default=None, metavar="NAME,...",
                   help="d(fold speed)/d(NAME) of every fold (rpm per SI unit), e.g. I1,I23,ze,ripple")
    c.add_argument("--steps-per-cycle", type=int, default=16,
                   help="RK4 steps per cycle of the fastest excitation (shooting; the start march of"
                        " hbm); default 16, as the sweeps, and raised as the sweeps raise it where the"
                        " highest mode (a planet mode) would take more than 2.5 rad per step at the"
                        " lowest speed")
    c.add_argument("--max-points", type=int, default=400,
                   help="most points on the branch before the continuation gives up (default 400)")
    c.add_argument("--no-middle", dest="middle", action="store_false",
                   help="where the branches from both ends end at limits (the TE tables' canard-like"
                        " families), do not trace the middle branch between them")
    c.add_argument("--sweep-points", type=int, default=31,
                   help="speeds of the up and down sweep drawn over branch.png with --out (default"
                        " 31; 0: no sweep)")
    c.add_argument("--out", metavar="DIR",
                   help="write orbits.json, branch.csv, branch.png, multipliers.png (and"
                        " fold_curve.png with --fold-curve; bearing_forces.png for a coupled train) here")
    c.set_defaults(func=cmd_orbits)
    return c


# ---- option parsing (every check before any computation) ------------------------------------
def _float(option, text, part, what):
    return speeds.number(text, part, what, option=option, unit="")


def parse_span(option: str, text, *, speed: bool = False):
    """``"A:B"`` to (A, B), finite, A != B; speeds also > 0 and within the speed limit."""
    return speeds.parse_span(text, option, speed=speed)


def parse_speed(text) -> float:
    """One speed (rev/min) for ``--rpm`` when the continuation is in another parameter."""
    text = "" if text is None else str(text)
    if ":" in text or "," in text:
        raise ParameterError(f"--rpm {text!r}: continuing in another parameter than rpm, --rpm is one"
                             " speed (rev/min), e.g. --rpm 7000; the range is --range A:B")
    return speeds.parse_speed(text, "--rpm")


def parse_fold_curve(text):
    """``"NAME:A:B[:STEP]"`` to (NAME, values from A to B, B included)."""
    usage = (f"--fold-curve {text!r}: write NAME:A:B[:STEP] (a parameter name, then its range in SI"
             " units), e.g. ripple:0:0.3 or ripple:0:0.3:0.05")
    parts = str(text).split(":")
    if len(parts) not in (3, 4) or not parts[0].strip():
        raise ParameterError(usage)
    name = parts[0].strip()
    a = _float("--fold-curve", text, parts[1], "start")
    b = _float("--fold-curve", text, parts[2], "stop")
    if a == b:
        raise ParameterError(f"--fold-curve {text!r}: the range is empty (start = stop = {a:g})")
    span = abs(b - a)
    if len(parts) == 4:
        step = _float("--fold-curve", text, parts[3], "step")
        if not step > 0:
            raise ParameterError(f"--fold-curve {text!r}: step = {step:g} must be > 0")
        if step > span:
            raise ParameterError(f"--fold-curve {text!r}: step {step:g} is longer than the range"
                                 f" {a:g}:{b:g}")
    else:
        step = span / FOLD_CURVE_STEPS
    k = span / step
    if k + 1 > MAX_FOLD_CURVE_VALUES:
        raise ParameterError(f"--fold-curve {text!r}: {math.floor(k) + 1} values; at most"
                             f" {MAX_FOLD_CURVE_VALUES} (take a larger step)")
    n = int(math.floor(k + 1e-9))
    values = a + math.copysign(step, b - a) * np.arange(n + 1)
    if abs(values[-1] - b) > 1e-9 * span:
        values = np.append(values, b)
    else:
        values[-1] = b
    return name, values


def parse_names(option: str, text) -> list:
    names = [n.strip() for n in str(text).split(",")]
    if not any(names):
        raise ParameterError(f"{option} {text!r}: name at least one parameter, e.g. I1,I23,ze,ripple")
    if any(not n for n in names):
        raise ParameterError(f"{option} {text!r}: an empty name in the comma list")
    if len(set(names)) != len(names):
        raise ParameterError(f"{option} {text!r}: a name is repeated")
    return names


def resolve_parameter(train, option: str, name: str) -> str:
    """The library's name of parameter ``name`` on ``train`` (a dotted name); ParameterError
    naming ``option`` if the train has no such parameter."""
    from ..model.paths import get_value, resolve_name  # lazy: a fast jaxgear --help

    try:
        dotted = resolve_name(train, name)
        get_value(train, dotted)
    except ParameterError as err:
        raise ParameterError(f"{option} {name!r}: {err}") from None
    return dotted


def _check_settable(train, option, text, dotted, values):
    """Each value of a range can be set (positive where physical, ...): checked before any work."""
    from ..model.paths import set_value  # lazy: a fast jaxgear --help

    for v in values:
        try:
            set_value(train, dotted, float(v))
        except ParameterError as err:
            raise ParameterError(f"{option} {text!r}: {err}") from None


class OrbitProgress:
    """Progress of a continuation on a terminal ``stream``: ``callable(points, value, branch=None)``,
    a status line redrawn in place (:func:`jaxgear._progress.progress_bar`); :meth:`finish` ends it."""

    def __init__(self, label, stream):
        self.label = label
        self.bar = ProgressBar(label, stream)

    def __call__(self, points, value, branch=None):
        count = f"{points} points" if float(points) == int(points) else f"scale {points:.3g}"
        self.bar.label = f"{self.label} ({branch})" if branch else self.label
        self.bar(note=f"{count}, at {value:.6g}")

    def finish(self):
        self.bar.close()


def orbit_progress(label: str, stream=None):
    """An :class:`OrbitProgress` when ``stream`` (default stderr) is a terminal, else None."""
    stream = stream or sys.stderr
    return OrbitProgress(label, stream) if is_terminal(stream) else None


# ---- the command ------------------------------------------------------------------------------
def cmd_orbits(args) -> int:
    """``jaxgear orbits``: continue the periodic orbits, report the branch, ``--json``, ``--out``."""
    from ..analysis.periodic import SPEED, excitation_only, excited_orders  # lazy: a fast jaxgear --help
    from ..analysis.response import frequency_response  # lazy: a fast jaxgear --help
    from ..model.equations import make_model  # lazy: a fast jaxgear --help

    cli.check_out_dir(args.out)
    # -- the range and the parameter
    name = (args.continue_in or "").strip()
    if not name:
        raise ParameterError(f"--continue-in {args.continue_in!r}: name the parameter (rpm, ripple,"
                             " torque, ...)")
    if name == SPEED:
        if args.range is not None:
            raise ParameterError(f"--range {args.range!r}: needs --continue-in NAME (a parameter other"
                                 " than rpm); continuing in rpm the range is --rpm A:B")
        if ":" not in str(args.rpm):
            raise ParameterError(f"--rpm {args.rpm!r}: continuing in rpm needs the speed range A:B"
                                 " (rev/min), e.g. 6900:7200")
        start, stop = parse_span("--rpm", args.rpm, speed=True)
        speed = None
    else:
        if args.range is None:
            raise ParameterError(f"--continue-in {name}: give the range of {name} as --range A:B"
                                 " (SI units); --rpm is then one speed")
        speed = parse_speed(args.rpm)
        start, stop = parse_span("--range", args.range)
    for option, value, least in (("--steps-per-cycle", args.steps_per_cycle, 4),
                                 ("--max-points", args.max_points, 2)):
        if value < least:
            raise ParameterError(f"{option} {value}: need an integer >= {least}")
    if args.sweep_points < 0 or args.sweep_points == 1:
        raise ParameterError(f"--sweep-points {args.sweep_points}: need 0 (no sweep) or at least 2")
    fold_curve_spec = parse_fold_curve(args.fold_curve) if args.fold_curve is not None else None
    gradient_names = (parse_names("--fold-gradient", args.fold_gradient)
                      if args.fold_gradient is not None else None)
    if fold_curve_spec is not None and name != SPEED:
        raise ParameterError(f"--fold-curve {args.fold_curve!r}: traces fold speeds, so it needs"
                             f" --continue-in rpm (not {name})")

    # -- the drivetrain and the names on it
    system = cli.build_system(args, ripple=args.ripple, ze=args.ze)
    if cli.is_coupled(system):
        # the modal coordinates are ordered by frequency: where a design parameter moves two
        # modes past each other the state's coordinates swap, and the continuation stalls
        for option, given in (("--fold-curve", fold_curve_spec is not None),):
            if given:
                raise ParameterError(f"{option} on a coupled train ({args.config}): the coupled model"
                                     " continues its orbits in rpm only: its modal coordinates are"
                                     " ordered by frequency, and where a design parameter moves two"
                                     " modes past each other they swap (docs/coupled.md, Status)")
        if gradient_names is not None:
            raise ParameterError(f"--fold-gradient on a coupled train ({args.config}): not checked on the"
                                 " coupled model yet (docs/coupled.md, Status)")
    train = excitation_only(system, args.excitation)
    parameter = name
    if name != SPEED:
        parameter = resolve_parameter(train, "--continue-in", name)
        if args.excitation == "mesh" and (name in RIPPLE_PARAMETERS or parameter.startswith("motor.ripple")
                                          or parameter == "motor.ze"):
            raise ParameterError(f"--continue-in {name} with --excitation mesh: the ripple is off;"
                                 " use --excitation all or ripple")
        _check_settable(train, "--range", args.range, parameter, (start, stop))
    gradient_params = None
    if gradient_names is not None:
        gradient_params = []
        for g in gradient_names:
            if g in (SPEED, name):
                raise ParameterError(f"--fold-gradient {g!r}: the fold's {name} is what the gradient"
                                     " is of; name design parameters (I1, I23, ze, ripple, ...)")
            gradient_params.append(resolve_parameter(train, "--fold-gradient", g))
            if gradient_params[-1] == parameter:
                raise ParameterError(f"--fold-gradient {g!r}: the same parameter as --continue-in {name}")
        if len(set(gradient_params)) != len(gradient_params):
            raise ParameterError(f"--fold-gradient {args.fold_gradient!r}: two names stand for the same"
                                 " parameter")
    fold_curve_param = None
    if fold_curve_spec is not None:
        fc_name, fc_values = fold_curve_spec
        if fc_name == SPEED:
            raise ParameterError(f"--fold-curve {args.fold_curve!r}: the fold speeds are the result;"
                                 " name a design parameter (ripple, torque, ...)")
        fold_curve_param = resolve_parameter(train, "--fold-curve", fc_name)
        _check_settable(train, "--fold-curve", args.fold_curve, fold_curve_param, fc_values)
    model = make_model(args.model, args.backlash, width=args.width,
                       damping_in_backlash=args.damping_in_backlash)
    if not excited_orders(train, model):
        raise ParameterError(f"--excitation {args.excitation}"
                             + (f" (--ripple {args.ripple:g})" if args.ripple is not None else " (no --ripple)")
                             + ": the train has no periodic excitation left, so its steady state is the"
                               " static equilibrium; give --ripple or another --excitation")
    problem = _problem(args, train, model, parameter, speed,
                       min(start, stop) if name == SPEED else speed)

    # -- the numerics
    t0, c0 = time.perf_counter(), compile_seconds(all_threads=True)
    progress = orbit_progress(f"orbits {args.method} in {name}")
    report = None if progress is None else (lambda label, n, v: progress(n, v, label))
    try:
        response = frequency_response(problem, start, stop, progress=report, max_points=args.max_points,
                                      method=args.method, middle=args.middle)
    except SolverError as err:
        raise SolverError(str(err).replace("raise max_points", "raise --max-points")) from None
    finally:
        if progress is not None:
            progress.finish()
    branch = response.branches[0]
    folds = [f for br in response.branches for f in br.folds()]
    gradients = None
    if gradient_params is not None:
        from ..analysis.folds import fold_gradient  # lazy: a fast jaxgear --help

        gradients = []
        for f in folds:
            g = fold_gradient(problem, f, list(gradient_params))
            gradients.append((f, {user: float(g[lib]) for user, lib in zip(gradient_names, gradient_params)}))
    curve = None
    if fold_curve_spec is not None:
        curve = _fold_curve(problem, folds, fold_curve_spec[0], fold_curve_param, fold_curve_spec[1])
    timing = {"total": time.perf_counter() - t0, "compile": compile_seconds(all_threads=True) - c0}

    payload = cli.with_ltca_report(args, orbits_payload(response, name, gradients, curve, timing))
    lines = summary_lines(args, system, model, response, name, start, stop, gradients, curve, timing,
                          problem)
    if args.out:
        sweep, sweep_s = None, None
        if name == SPEED and args.sweep_points:
            sweep, sweep_s = _overlay_sweep(train, model, start, stop, args.sweep_points)
            lines.append(f"  overlay sweep (up and down, {args.sweep_points} speeds): {sweep_s:.2f} s")
        files = output_files(args, system, model, response, name, curve, payload, sweep)

        lines.append("wrote " + ", ".join(write_all(args.out, files)))
    cli._emit(args, payload, "\n".join(lines))
    return 0


def _problem(args, train, model, parameter, speed, rpm_min):
    """The periodic problem; its RK4 steps raised as the sweeps raise theirs where a stiff mode
    (a planet mode) needs it at ``rpm_min``, the lowest speed of the run."""
    if args.method == "hbm":
        from ..analysis.hbm import harmonic_balance  # lazy: a fast jaxgear --help

        return harmonic_balance(train, model, parameter=parameter, rpm=speed,
                                steps_per_cycle=args.steps_per_cycle, rpm_min=rpm_min)
    from ..analysis.shooting import shooting  # lazy: a fast jaxgear --help

    return shooting(train, model, parameter=parameter, rpm=speed, steps_per_cycle=args.steps_per_cycle,
                    rpm_min=rpm_min)


class _Curve:
    """A fold curve as reported: ``name`` (as given), ``values`` (K,), ``folds`` (K, F) rpm, ``cusp``
    (NaN if none); without folds on the branch, F = 0."""

    def __init__(self, name, values):
        self.name, self.values = name, np.asarray(values, float)
        self.folds, self.cusp = np.zeros((self.values.size, 0)), float("nan")
        self.cusp_at = float("nan")


def _fold_curve(problem, folds, user_name, param, values):
    if not folds:
        return _Curve(user_name, values)
    from ..analysis.folds import fold_curve  # lazy: a fast jaxgear --help

    curve = fold_curve(problem, folds, param, values)
    out = _Curve(user_name, curve.values)          # labelled with the name given
    out.folds = np.asarray(curve.folds, float).reshape(out.values.size, -1)
    out.cusp = float("nan") if curve.cusp is None else float(curve.cusp)
    out.cusp_at = float(getattr(curve, "cusp_at", float("nan")))
    return out


def _overlay_sweep(train, model, start, stop, points):
    """Up and down sweep of the band (rpm), for the markers of branch.png; (SweepResult, seconds)."""
    from ..analysis.sweep import sweep_continuation  # lazy: a fast jaxgear --help

    t0 = time.perf_counter()
    grid = np.linspace(min(start, stop), max(start, stop), int(points))
    res = sweep_continuation(train, model, grid, direction="both",
                             progress=progress_bar("overlay sweep", unit=" speeds"))
    return res, time.perf_counter() - t0



__all__ = ["add_orbits_command", "cmd_orbits", "parse_span", "parse_speed", "parse_fold_curve",
           "parse_names", "resolve_parameter", "orbits_payload", "branch_columns", "orbit_progress"]
