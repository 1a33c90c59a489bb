"""The ``jaxgear`` command line.

Every command takes the drivetrain either from the paper's tables
(``--train A --torque 200``) or from a file (``--config FILE``), then
``--damping steady|transient`` and any number of ``--set NAME=VALUE`` overrides
(SI units; ``jaxgear config --names`` lists the names).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import threading

import numpy as np

from .. import config as cfg
from .._errors import ParameterError, SolverError
from .._progress import progress_bar
from ..examples import example_names, example_toml
from ..model.graph import as_train, mesh_labels
from ..model.mechanics import is_grounded
from ..model.params import Drivetrain
from ..model.presets import DRIVELINE_FREQUENCY_HZ
from ..output import WRITING, csv_bytes, figure_bytes, history_columns, write_all
from ..speeds import parse_speed
from .campbell import add_campbell_command, cmd_sweep_linear
from .coupled import (coupled_modes_command, coupled_simulate_files, coupled_simulate_text, coupled_sweep_columns,
                      coupled_sweep_lines, coupled_sweep_payload, write_coupled)
from .common import (ALL_FIGURES, EXIT_BAD_INPUT, EXIT_SOLVER, LINEAR_MODEL_HELP, _common,
                     _emit, _model_options, _with_damping, add_model_option, backlash_label, build_system,
                     check_model_name, check_out_dir, excitation_label, is_coupled, join_negative_values, linear_dof, parse_rpm,
                     progress_reaching, reached, train_label)
from .excitation import add_excitation_options, apply_excitation, with_tooth_tables
from .ltca import add_ltca_command
from .orbits import add_orbits_command
from .sensitivity import add_sensitivity_command
from .study import add_study_command
from .transient import add_transient_command

#: Exit status after Ctrl-C (128 + SIGINT), as a shell reports it.
EXIT_INTERRUPTED = 130
#: Exit status when stdout was closed early (128 + SIGPIPE), e.g. ``jaxgear config | head``.
EXIT_BROKEN_PIPE = 141

# ---- commands ---------------------------------------------------------------------
def cmd_config(args) -> int:
    """Write the drivetrain as TOML: graph form (default), the paper's form, or an example."""
    source = None
    if args.example is not None:
        if args.config is not None or args.train is not None or args.torque is not None:
            raise ParameterError("--example replaces --config/--train/--torque: give one of them")
        text = example_toml(args.example)
        if not (args.overrides or args.damping or args.names or args.format == "paper"
                or args.excitation == "ltca"):
            sys.stdout.write(text)                 # as shipped, with its comments
            return 0
        system = cfg.parse_config(text, f"example {args.example!r}")
        if args.damping is not None:
            system = _with_damping(system, args.damping)
        system = cfg.apply_overrides(system, args.overrides)
        system = apply_excitation(system, args)
    else:
        system = build_system(args)
        if is_coupled(system):
            return write_coupled(args, system)
        if args.config is None:
            source = {"train": args.train or "A",
                      "torque_nm": 200.0 if args.torque is None else args.torque,
                      "damping": args.damping or "steady"}
            if args.format == "graph":
                source["fd_hz"] = DRIVELINE_FREQUENCY_HZ
    if args.names:
        print("Names for --set NAME=VALUE:")
        print(cfg.describe_names(system))
        return 0
    if args.format == "paper":
        if not isinstance(system, Drivetrain):
            raise ParameterError("--format paper writes the paper's two-stage Drivetrain only; this"
                                 " drivetrain is a gear-train graph (use --format graph)")
        sys.stdout.write(cfg.to_toml(cfg.system_to_dict(system, source)))
    else:
        tables = getattr(args, "ltca_tooth", None)
        if tables:
            # the contact model's geometry and calibration travel with the computed series
            system = with_tooth_tables(as_train(system), tables)
        sys.stdout.write(cfg.graph_to_toml(system, source))
    return 0


def cmd_modes(args) -> int:
    from ..analysis.modes import modes  # lazy: a fast jaxgear --help

    check_out_dir(args.out)
    system = build_system(args)
    if is_coupled(system):
        return coupled_modes_command(args, system)
    if args.rpm is not None:
        raise ParameterError("--rpm sets the spin of a coupled train's gyroscopic terms; the torsional"
                             " model's modes do not depend on speed (leave --rpm out)")
    dof = 3 if is_grounded(system, linear_dof(args.model)) else 2
    m = modes(system, dof)
    d = m.to_dict()
    coords = d["coordinates"]
    lines = [f"Linearised {'general' if dof == 3 else 'drive-mode'} model, {len(d['frequencies_hz'])} modes"
             " (drive-side contact, mean stiffness):",
             "  mode  f_n (Hz)   zeta     shape by coordinate (" + ", ".join(coords) + "), first = 1"]
    for i, (f, z, s) in enumerate(zip(d["frequencies_hz"], d["damping_ratios"], d["mode_shapes"])):
        lines.append(f"  {i + 1:4d}  {f:9.2f}  {z:7.4f}  [" + ", ".join(f"{v:.4g}" for v in s) + "]")
    if "body_shapes" in d:
        lines.append("  mode  body rotations (" + ", ".join(d["bodies"]) + "), largest = 1")
        for i, s in enumerate(d["body_shapes"]):
            lines.append(f"  {i + 1:4d}  [" + ", ".join(f"{v:.4g}" for v in s) + "]")
    if args.out:
        from ..plotting import mode_shapes_figure  # lazy: matplotlib

        fig = mode_shapes_figure(m, f"{'general' if dof == 3 else 'drive-mode'} model modes, {len(m.bodies)} bodies: {float(np.asarray(system.motor.torque)):g} N m")
        paths = write_all(args.out, {"mode_shapes.png": figure_bytes(fig),
                                     "modes.json": json.dumps(d, indent=1).encode()})
        lines.append("wrote " + ", ".join(paths))
    _emit(args, d, "\n".join(lines))
    return 0


def cmd_simulate(args) -> int:
    from ..analysis.metrics import steady_metrics  # lazy: a fast jaxgear --help
    from ..model.equations import make_model  # lazy: a fast jaxgear --help
    from ..analysis.simulate import simulate  # lazy: diffrax

    check_out_dir(args.out)
    rpm = parse_speed(args.rpm)
    system = build_system(args, ripple=args.ripple, ze=args.ze)
    model = make_model(args.model, args.backlash, width=args.width,
                       damping_in_backlash=args.damping_in_backlash)
    reached("simulate")                           # test hook (TEST_READY_ENV)
    hist = simulate(system, model, rpm, args.duration)
    m = steady_metrics(hist)
    payload = {k: m[k] for k in ("rms_um", "mean_force_n", "max_force_ratio", "separated_fraction")}
    payload["motion"] = m["motion"]
    names = hist.names[:len(m["rms_um"])] if hist.names else [str(j + 1) for j in range(len(m["rms_um"]))]
    payload["meshes"] = list(names)

    def row(label, key, spec, unit=""):
        return f"  {label:16s}= " + ", ".join(format(v, spec) for v in m[key]) + unit

    what = f"{args.model} model, {backlash_label(model)}, {train_label(args, system)}"
    text = "\n".join([
        f"{what}, {excitation_label(args)}:",
        f"  at {rpm:g} rpm, {args.duration:g} s ({hist.num_steps} steps); metrics over the"
        f" second half; meshes {', '.join(names)}:",
        row("rms q", "rms_um", ".4f", " um"), row("mean F", "mean_force_n", ".1f", " N"),
        row("max |F|/Fbar", "max_force_ratio", ".3f"), row("separated frac.", "separated_fraction", ".4f"),
        f"  {'motion':16s}= " + ", ".join(m["motion"])])
    if is_coupled(system):
        text += "\n" + "\n".join(coupled_simulate_text(system, hist, payload))
    if args.out and is_coupled(system):
        paths = write_all(args.out, coupled_simulate_files(system, hist, f"{what}, {rpm:g} rpm"))
        text += "\nwrote " + ", ".join(paths)
    elif args.out:
        from ..plotting import time_history_figure  # lazy: matplotlib

        cols = history_columns(hist, hist.contact_state)
        fig = time_history_figure(hist, f"{what}, {rpm:g} rpm"
                                        + (", LTCA excitation" if args.excitation == "ltca" else ""),
                                  mesh_frequencies_hz=np.asarray(system.mesh_orders, float) * rpm / 60.0)
        paths = write_all(args.out, {"simulate.csv": csv_bytes(cols),
                                     "simulate.png": figure_bytes(fig)})
        text += "\nwrote " + ", ".join(paths)
    _emit(args, payload, text)
    return 0


def cmd_sweep(args) -> int:
    if args.method == "linear":
        return cmd_sweep_linear(args)
    from ..model.equations import make_model  # lazy: a fast jaxgear --help
    from ..analysis.metrics import MOTION_NAMES  # lazy: a fast jaxgear --help
    from ..analysis.sweep import choose_windows, coexistence, sweep_continuation  # lazy: a fast jaxgear --help

    check_out_dir(args.out)
    rpm = parse_rpm(args.rpm)

    system = build_system(args, ripple=args.ripple, ze=args.ze)
    if is_coupled(system) and args.model not in (None, "nti", "ntv"):
        raise ParameterError(f"--model {args.model}: a coupled train runs the drive-mode models nti and ntv"
                             " (its load is the balanced torque on the [load] body)")
    model = make_model(args.model, args.backlash, width=args.width,
                       damping_in_backlash=args.damping_in_backlash)
    windows = choose_windows(system, rpm, steps_per_cycle=args.steps_per_cycle,
                             measure_revs=args.measure_revs)
    res = sweep_continuation(system, model, rpm, direction=args.direction, windows=windows,
                             progress=progress_reaching(progress_bar(f"sweep {args.direction}", unit=" speeds"),
                                                        "sweep"))
    nm = len(system.mesh_orders)
    first = next(iter(res.branches.values()))
    payload = {"rpm": rpm.tolist(), "meshes": list(first.names[:nm]), "shafts": list(first.names[nm:])}
    for lab, br in res.branches.items():
        payload[lab] = {"rms_um": (br.rms[:, :nm].T * 1e6).tolist(), "motion": [list(m) for m in zip(*br.motion_names())],
                        "max_force_ratio": br.max_force_ratio.T.tolist(),
                        "separated_fraction": br.separated_fraction.T.tolist(),
                        "force_rms_n": br.force_rms.T.tolist(),
                        "shaft_torque_rms_nm": br.torque_rms.T.tolist()}
    payload["timing_s"] = {k: round(v, 4) for k, v in res.timing_s.items()}
    payload["windows"] = windows.note
    coupled = is_coupled(system)
    if coupled:                       # the rows after the meshes are modes and bearing forces
        coupled_sweep_payload(system, res, payload)
    what = f"{model.name} model, {backlash_label(model)}, {train_label(args, system)}"
    lines = [f"{what}, {excitation_label(args)}:",
             f"  sweep over {rpm[0]:g}-{rpm[-1]:g} rpm ({rpm.size} speeds),"
             f" {args.direction}: {res.timing_s['total']:.2f} s (compile {res.timing_s['compile']:.2f} s)",
             f"  windows: {windows.note}"]
    meshes = list(first.names[:nm])
    q = mesh_labels(meshes, "q")
    for lab, br in res.branches.items():
        i = int(np.argmax(br.rms[:, 0]))
        sep = br.rpm[br.motion[:, 0] > 0]
        lines.append(f"  {lab:4s}: peak {q[0]} rms {br.rms[i, 0] * 1e6:.3f} um at {br.rpm[i]:g} rpm;"
                     f" mesh {meshes[0]} separates at {sep.size} speeds"
                     + (f" ({sep.min():g}-{sep.max():g} rpm)" if sep.size else "")
                     + "".join(f"; mesh {meshes[j]} at {int(np.sum(br.motion[:, j] > 0))}"
                               for j in range(1, nm)))
    if args.direction == "both":
        for lo, hi in coexistence(res, 0):
            lines.append(f"  up and down differ (two stable motions) in {lo:g}-{hi:g} rpm")
    if coupled:
        lines += coupled_sweep_lines(system, payload)
    if args.out and coupled:
        from ..plotting import bearing_sweep_figure  # lazy: matplotlib

        fig = bearing_sweep_figure(res, system, f"{system.name}: {model.name}, {backlash_label(model)},"
                                                f" {excitation_label(args)}")
        paths = write_all(args.out, {"bearing_forces.png": figure_bytes(fig),
                                     "sweep.csv": csv_bytes(coupled_sweep_columns(system, res)),
                                     "sweep.json": json.dumps(payload, indent=1).encode()})
        lines.append("wrote " + ", ".join(paths))
    elif args.out:
        from ..figures import resonance_marks  # lazy: a fast jaxgear --help
        from ..plotting import sweep_figure  # lazy: matplotlib

        cols = {"rpm": rpm}
        curves = []
        def col(symbol):         # per mesh: the paper's rms_q1 ..., else rms_q_NAME (mesh_labels)
            return mesh_labels(meshes, symbol)

        for lab, br in res.branches.items():
            for j, key in enumerate(col("rms_q")):
                cols[f"{lab}_{key}_um"] = br.rms[:, j] * 1e6
            for j in range(nm):
                cols[f"{lab}_{col('p2p_q')[j]}_um"] = br.p2p[:, j] * 1e6
                cols[f"{lab}_{col('max_force_ratio')[j]}"] = br.max_force_ratio[:, j]
                cols[f"{lab}_{col('separated_fraction')[j]}"] = br.separated_fraction[:, j]
                cols[f"{lab}_{col('motion')[j]}"] = [MOTION_NAMES[int(c)] for c in br.motion[:, j]]
                cols[f"{lab}_{col('force_rms')[j]}_n"] = br.force_rms[:, j]
            for i, name in enumerate(br.names[nm:]):
                cols[f"{lab}_torque_rms_{name}_nm"] = br.torque_rms[:, i]
        from ..plotting import updown_style  # lazy: matplotlib

        styles = dict(zip(("up", "down"), updown_style("C0")))
        curves = [(lab, br, styles[lab]) for lab, br in res.branches.items()]
        ze = float(np.asarray(system.motor.ze))
        fig = sweep_figure(curves, resonance_marks(system, ze, (rpm[0], rpm[-1])),
                           f"{model.name}, {backlash_label(model)}, {train_label(args, system)}"
                           + (", LTCA excitation" if args.excitation == "ltca" else "")
                           + f": {float(np.asarray(system.motor.torque)):g} Nm,"
                           f" That = {float(np.asarray(system.motor.effective_ripple[0])):g}, Ze = {ze:g}",
                           coordinates=tuple(range(nm)))
        paths = write_all(args.out, {"sweep.csv": csv_bytes(cols), "sweep.png": figure_bytes(fig)})
        lines.append("wrote " + ", ".join(paths))
    _emit(args, payload, "\n".join(lines))
    return 0


def cmd_reproduce(args) -> int:
    from .. import figures  # lazy: a fast jaxgear --help

    check_out_dir(args.out)
    names = list(ALL_FIGURES) if args.figure == "all" else [args.figure]
    summary = {}
    written = []
    runner = figures.FigureRunner()             # its cache: each distinct run of these figures once
    for name in names:
        figs, summ = runner.run_figure(name, progress=progress_bar(name, unit=" speeds"))
        written += write_all(args.out, {f"{stem}.png": figure_bytes(f) for stem, f in figs.items()})
        summary[name] = summ
    if args.json:
        print(json.dumps(summary))
    else:
        print("\n".join(f"wrote {p}" for p in written))
    return 0


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="jaxgear", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)

    c = sub.add_parser("config", help="write the drivetrain as an editable TOML file")
    _common(c)
    c.add_argument("--names", action="store_true",
                   help="list the --set names of the drivetrain (short names, dotted names)")
    c.add_argument("--example", choices=example_names(), default=None,
                   help="write a worked gear-train file (graph form) instead")
    c.add_argument("--format", choices=["graph", "paper"], default="graph",
                   help="graph: [[body]]/[[mesh]]/[[shaft]] tables (default); paper: the paper's"
                        " [inertia]/[gears]/[mesh1]... tables (the paper's Drivetrain only)")
    add_excitation_options(c)
    c.set_defaults(func=cmd_config)

    c = sub.add_parser("modes", help="natural frequencies, mode shapes, damping ratios")
    _common(c)
    add_model_option(c, None, LINEAR_MODEL_HELP)
    c.add_argument("--out", metavar="DIR", help="write mode_shapes.png and modes.json here")
    c.add_argument("--rpm", default=None, help="coupled trains: the motor shaft's speed (rpm) for the"
                   " gyroscopic split (default: at rest)")
    add_excitation_options(c)
    c.set_defaults(func=cmd_modes, command_name="modes")

    c = sub.add_parser("simulate", help="time history at one speed")
    _common(c)
    _model_options(c, default_model="nti")
    c.add_argument("--rpm", required=True, help="input speed Omega1 (rev/min), one speed")
    c.add_argument("--duration", type=float, default=0.3, help="simulated time (s)")
    c.add_argument("--out", metavar="DIR", help="write simulate.csv and simulate.png here (a coupled"
                   " train: simulate.csv with every bearing's force, and bearing_spectrum.png)")
    add_excitation_options(c)
    c.set_defaults(func=cmd_simulate)

    c = sub.add_parser("sweep", help="steady-state forced response over a speed grid")
    _common(c)
    _model_options(c, default_model="nti")
    c.add_argument("--rpm", default="4000:20000:100",
                   help="speeds in rev/min, each > 0: start:stop:step (stop included, on the grid"
                        " start + k step) or a comma list")
    c.add_argument("--method", choices=["rk4", "linear"], default="rk4",
                   help="rk4: time-marching continuation with backlash (default); linear: the"
                        " frequency-domain response, every mesh in contact at mean stiffness"
                        " (fast; no up/down, ignores --direction/--backlash/--steps-per-cycle)")
    c.add_argument("--direction", choices=["up", "down", "both"], default="both")
    c.add_argument("--steps-per-cycle", type=int, default=16,
                   help="RK4 steps per period of the fastest fundamental excitation (default 16)")
    c.add_argument("--measure-revs", type=float, default=None,
                   help="measuring window in revolutions (default: from tau_f, capped at 8)")
    c.add_argument("--out", metavar="DIR", help="write sweep.csv and sweep.png here")
    add_excitation_options(c)
    c.set_defaults(func=cmd_sweep)

    c = sub.add_parser("reproduce", help="redraw a figure of the paper from the built-in data")
    c.add_argument("figure", choices=("all",) + ALL_FIGURES)
    c.add_argument("--out", metavar="DIR", default="figures", help="folder for the PNGs (default figures/)")
    c.add_argument("--json", action="store_true", help="print the figures' numbers as JSON")
    c.set_defaults(func=cmd_reproduce)

    add_excitation_options(add_transient_command(sub, _common))
    add_ltca_command(sub, _common)
    add_excitation_options(add_sensitivity_command(sub, _common))
    add_excitation_options(add_campbell_command(sub, _common))
    add_orbits_command(sub, _common)
    add_study_command(sub)
    return p


def main(argv=None) -> int:
    """Run ``jaxgear`` with the arguments ``argv`` (default ``sys.argv[1:]``); the exit status.

    0 success, 2 bad input (one line on stderr naming the option, value and unit;
    nothing written), 3 solver failure, 130 interrupted (Ctrl-C: one line
    ``jaxgear COMMAND: interrupted``), 141 stdout closed early (``| head``: no message).

    With ``argv`` None (the ``jaxgear`` console script) the command runs in a worker
    thread, so that Ctrl-C is answered at once even while XLA computes, and an
    interrupt ends the process with ``os._exit(130)``: no interpreter shutdown runs
    while an XLA thread is busy (which can abort the process), and a set of output
    files being written is finished first (:data:`jaxgear.output.WRITING`). Called with
    a list (tests, notebooks) an interrupt returns 130 instead.
    """
    console = argv is None
    argv = join_negative_values(sys.argv[1:] if console else argv)
    command = argv[0] if argv and not argv[0].startswith("-") else ""
    try:
        args = _parser().parse_args(argv)
        command = args.command
        code = _in_worker(_run, args) if console else _run(args)
    except KeyboardInterrupt:
        return _interrupted(command, console)
    except BrokenPipeError:
        code = _broken_pipe()
    return code


def console() -> None:
    """The ``jaxgear`` console script: :func:`main`, then the process ends with its exit
    status once the output is flushed, skipping the interpreter's shutdown (tearing down
    the XLA runtime and the compiled programs takes 0.1-0.3 s a command, longer than some
    commands themselves: benchmarks/startup.py). Every output file is closed by then
    (written whole by :func:`jaxgear.output.write_all`). ``main()`` called in a process
    of its own (tests, notebooks) returns instead."""
    _exit_now(main())


def _exit_now(code: int) -> None:
    """``os._exit(code)`` once stdout and stderr are flushed and no output file is being written."""
    import logging   # lazy: only the console script ends this way

    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            if stream is sys.stdout:
                code = code or _broken_pipe()
    logging.shutdown()
    WRITING.acquire(timeout=60)        # a set of files still being written is finished first
    os._exit(code)


def _run(args) -> int:
    """Check ``--out`` first (before any work), run the command, map errors to exit codes."""
    try:
        check_out_dir(getattr(args, "out", None))
        check_model_name(getattr(args, "model", None))
        code = args.func(args)
        sys.stdout.flush()                 # a closed pipe shows here, inside the handlers
        return code
    except ParameterError as err:
        print(f"jaxgear {args.command}: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SolverError as err:
        print(f"jaxgear {args.command}: solver error: {err}", file=sys.stderr)
        return EXIT_SOLVER
    except ValueError as err:
        print(f"jaxgear {args.command}: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        raise                              # stdout closed by its reader: main() answers it
    except OSError as err:
        # e.g. a write that the up-front check of --out could not foresee (full disk, permissions)
        where = getattr(args, "out", None)
        what = f"--out {where}: " if where is not None else ""
        name = f"{err.filename}: " if err.filename else ""
        print(f"jaxgear {args.command}: error: {what}{name}{err.strerror or err}", file=sys.stderr)
        return EXIT_BAD_INPUT


def _in_worker(fn, args) -> int:
    """``fn(args)`` in a daemon thread; the main thread waits where Ctrl-C reaches it at once.

    The command's stop event travels as ``args.stop_event``: a study's first Ctrl-C sets
    it (the study stops after its running batch), the second interrupts at once.
    """
    box = {}
    finished = threading.Event()
    stop = args.stop_event = threading.Event()

    def work():
        try:
            box["code"] = fn(args)
        except BaseException as err:   # re-raised in the main thread
            box["error"] = err
        finally:
            finished.set()

    t = threading.Thread(target=work, name=f"jaxgear-{args.command}", daemon=True)
    t.start()
    # Event.wait, not Thread.join: a join cut short by Ctrl-C can leave the thread
    # looking finished while it still runs (CPython gh-90882)
    while not finished.is_set():
        try:
            finished.wait(0.05)
        except KeyboardInterrupt:
            if args.command != "study" or stop.is_set():
                raise
            # a study stops after its running batch, which is then written: nothing is lost
            stop.set()
            print("jaxgear study: interrupted: stopping after the running batch"
                  " (Ctrl-C again to stop at once)", file=sys.stderr, flush=True)
    if "error" in box:
        raise box["error"]
    return box["code"]


def _interrupted(command: str, console: bool) -> int:
    if console:
        signal.signal(signal.SIGINT, signal.SIG_IGN)     # a second Ctrl-C changes nothing now
    try:
        print(f"jaxgear {command}: interrupted" if command else "jaxgear: interrupted",
              file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass
    if not console:
        return EXIT_INTERRUPTED
    WRITING.acquire(timeout=60)        # let a set of files being written finish
    os._exit(EXIT_INTERRUPTED)


def _broken_pipe() -> int:
    """stdout was closed by its reader: no traceback, and no second error at exit."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
    return EXIT_BROKEN_PIPE


if __name__ == "__main__":
    sys.exit(main())
