"""Command-line pieces of the tooth contact model: ``jaxgear ltca`` and ``--excitation ltca``.

``cli.py`` wires these in:

* :func:`add_ltca_command` registers ``jaxgear ltca``;
* :func:`add_excitation_options` adds ``--excitation tables|ltca`` and the tooth
  modification options to another command, and :func:`apply_excitation` (or
  :func:`build_system_with_excitation`, which also allows torques the paper does not
  tabulate) swaps both meshes' excitations for the contact model's.

Modification amounts are in um on the command line. ``--train B`` and ``--train C``
take Table 3's crowns; an explicit option overrides the train's value.
"""

from __future__ import annotations

import argparse
import dataclasses
import json

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError
from ..contact.face import FACES
from ..io.config_files import read_config
from ..io.files import check_out_dir
from ..io.output import csv_bytes, figure_bytes, write_all
from ..io.overrides import parse_assignment
from ..model.graph import GearTrain
from ..model.params import validate
from ..model.presets import paper_radii

UM = 1e-6   # m per um; the contact model itself is imported by the commands that run it

EXCITATIONS = ("tables", "ltca")


def _um_values(text: str):
    """``"5"`` (both meshes) or ``"5,7"`` (mesh 1, mesh 2), in um."""
    parts = [p.strip() for p in str(text).split(",")]
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: give um as a number or two (mesh 1,mesh 2)") from None
    if len(vals) not in (1, 2):
        raise argparse.ArgumentTypeError(f"{text!r}: give one value or two (mesh 1,mesh 2)")
    return tuple(vals) if len(vals) == 2 else (vals[0], vals[0])


def _modification_options(parser) -> None:
    g = parser.add_argument_group("tooth modifications (um; one value for both meshes or 'mesh1,mesh2')")
    g.add_argument("--profile-crown", type=_um_values, default=None, metavar="UM",
                   help="profile crown at the ends of the active path, um (default: the train's, Table 3)")
    g.add_argument("--lead-crown", type=_um_values, default=None, metavar="UM",
                   help="lead crown at the face ends, um (default: the train's, Table 3)")
    g.add_argument("--tip-relief", type=_um_values, default=None, metavar="UM",
                   help="tip relief at each tip, um (default 0)")
    g.add_argument("--tip-relief-length", type=_um_values, default=None, metavar="UM",
                   help="roll length of each relief zone, um (default (eps_alpha - 1) p_bt)")
    g.add_argument("--tip-relief-shape", choices=["linear", "parabolic"], default="linear")
    g.add_argument("--ltca-definition", choices=["tangent", "secant"], default=None,
                   help="how the loaded TE splits into unloaded TE and deflection: tangent (default:"
                        " k = dF/d delta, the small-vibration stiffness; q_s = Fbar/k, eps = delta -"
                        " q_s) or secant (the textbook split: eps = TE at vanishing load,"
                        " k = Fbar/(delta - eps))")
    g.add_argument("--ltca-face", choices=["coupled", "independent"], default=None,
                   help="slices along the face: coupled by a shear layer (default, docs/model.md 11)"
                        " or independent (a Winkler foundation, for comparison)")
    g.add_argument("--calibrate-kbar", type=_calibration_values, default=None, metavar="N_PER_UM",
                   help="scale the slice stiffness so that the mean mesh stiffness is this (N/um;"
                        " 'mesh1,mesh2' (a graph train: one per mesh, in mesh order), any may be left empty;"
                        " jaxgear ltca: one value for"
                        " --mesh). Off by default: the model's own stiffness is its prediction")
    g.add_argument("--calibrate-from", type=_calibration_files, default=None, metavar="FILE.csv",
                   help="as --calibrate-kbar, to the mean stiffness of a TE/stiffness curve in the"
                        " CSV import's layout ('mesh1.csv,mesh2.csv', either may be empty)")


def _split_per_mesh(text: str, convert, what: str):
    parts = [p.strip() for p in str(text).split(",")]
    if all(not p for p in parts):
        raise argparse.ArgumentTypeError(f"{text!r}: give {what} for one mesh or one per mesh"
                                         " ('mesh1,mesh2,...')")
    return tuple(convert(p) if p else None for p in parts)


def _calibration_values(text: str):
    """``"831"`` or ``"668,831"`` or ``",831"``: reference mean stiffness per mesh (N/um)."""
    def num(p):
        try:
            v = float(p)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: {p!r} is not a stiffness in N/um") from None
        if not (np.isfinite(v) and v > 0):
            raise argparse.ArgumentTypeError(f"{text!r}: a stiffness must be positive and finite (N/um)")
        return v
    return _split_per_mesh(text, num, "a stiffness in N/um")


def _calibration_files(text: str):
    """``"ref.csv"`` or ``"m1.csv,m2.csv"`` or ``",m2.csv"``: curves to calibrate each mesh to."""
    return _split_per_mesh(text, str, "a CSV file")


def solver_from_args(args) -> dict:
    """Options of :func:`jaxgear.contact.ltca.solve_contact` from ``--ltca-definition/--ltca-face``."""
    return {"definition": getattr(args, "ltca_definition", None) or "tangent",
            "face": FACES[getattr(args, "ltca_face", None) or "coupled"]()}


def calibration_targets(args, meshes: int, selected: int | None = None):
    """Per mesh: None, ("kbar", N/um) or ("csv", path), from the calibration options.

    ``selected`` (``jaxgear ltca --mesh``) lets one value stand for that mesh; otherwise
    a single value is ambiguous on a train of several meshes and is refused.
    """
    out = [None] * meshes
    for opt, kind in (("calibrate_kbar", "kbar"), ("calibrate_from", "csv")):
        vals = getattr(args, opt, None)
        if vals is None:
            continue
        flag = "--" + opt.replace("_", "-")
        if len(vals) == 1:
            if selected is None and meshes > 1:
                raise ParameterError(f"{flag} {vals[0]}: the train has {meshes} meshes; give one value"
                                     f" per mesh ('mesh1,mesh2', either may be empty)")
            index = [selected - 1 if selected is not None else 0]
            vals = [vals[0]]
        else:
            if len(vals) != meshes and selected is None:
                raise ParameterError(f"{flag}: {len(vals)} values for {meshes} meshes")
            index = list(range(len(vals)))
        for i, v in zip(index, vals):
            if v is None:
                continue
            if out[i] is not None:
                raise ParameterError(f"mesh {i + 1}: give --calibrate-kbar or --calibrate-from, not both")
            out[i] = (kind, v)
    return out


def calibrate_pairs(pairs, mods, forces, targets, solver, teeth=None):
    """``pairs`` with the stiffness scale of each calibrated mesh, and a JSON-ready report.

    Returns (pairs, report) where report is one dict per mesh: ``stiffness_scale``
    and, when calibrated, ``calibrated_to_kbar_n_per_um`` and ``calibrated_from``.
    """
    from ..contact.ltca import calibrate_stiffness_scale, reference_kbar_from_csv  # lazy: contact model

    out, report = [], []
    for j, (pair, target) in enumerate(zip(pairs, targets)):
        entry = {"stiffness_scale": float(np.asarray(pair.stiffness_scale))}
        if target is not None:
            kind, v = target
            if kind == "kbar":
                kbar = v * 1e6
            else:
                z1 = None if teeth is None else teeth[j]
                kbar = reference_kbar_from_csv(v, teeth=z1, force_n=float(forces[j]))
                entry["calibrated_from"] = str(v)
            scale = calibrate_stiffness_scale(pair, mods[j], forces[j], kbar, **solver)
            pair = eqx.tree_at(lambda p: p.stiffness_scale, pair, jnp.asarray(scale, float))
            entry.update(stiffness_scale=scale, calibrated_to_kbar_n_per_um=kbar / 1e6)
        out.append(pair)
        report.append(entry)
    return out, report


def modifications_from_args(args, train: str | None = None) -> tuple[Modifications, Modifications]:
    """(mesh 1, mesh 2) :class:`Modifications`: Table 3's for the train, then explicit options."""
    from ..contact.ltca import Modifications, table3_modifications  # lazy: contact model

    train = train or getattr(args, "train", None) or "A"
    base = table3_modifications(train)
    out = []
    for j in range(2):
        m = base[j]

        def pick(name, default, j=j):
            v = getattr(args, name, None)
            return default if v is None else v[j] * UM

        length = getattr(args, "tip_relief_length", None)
        out.append(Modifications(
            profile_crown_m=pick("profile_crown", m.profile_crown_m),
            lead_crown_m=pick("lead_crown", m.lead_crown_m),
            tip_relief_m=pick("tip_relief", m.tip_relief_m),
            tip_relief_length_m=None if length is None else length[j] * UM,
            tip_relief_shape=getattr(args, "tip_relief_shape", None) or "linear",
        ))
    return tuple(out)


# ---- jaxgear ltca ------------------------------------------------------------------
def add_ltca_command(subparsers, common):
    """Register ``jaxgear ltca``. ``common`` adds the shared drivetrain options."""
    p = subparsers.add_parser(
        "ltca", help="mesh excitations k(t), q_s(t), eps(t) from the tooth contact model",
        description="Quasi-static loaded tooth contact of one mesh of the paper's Table 1 geometry"
                    " at the given torque, or of one mesh of a graph file (--config) from its"
                    " [mesh.tooth] table at its mean mesh force; prints kbar, dbar and the Fourier"
                    " terms (Eqs. 3b-3d).")
    common(p)
    _modification_options(p)
    p.add_argument("--mesh", default="1", metavar="MESH",
                   help="the paper's mesh 1 (g1-g2) or 2 (g3-g4); with --config a mesh name or its"
                        " number in mesh order (default 1)")
    p.add_argument("--harmonics", type=int, default=3, help="Fourier terms K (default 3)")
    p.add_argument("--instant", type=float, default=0.0, metavar="RHO",
                   help="mesh-cycle fraction in [0, 1) of the load map that --out draws (default 0)")
    p.add_argument("--out", metavar="DIR",
                   help="write here: ltca_meshJ.png (k, q_s, eps over the cycle), ltca_meshJ.csv,"
                        " ltca_meshJ_load_map.png (load over the face at --instant) and"
                        " ltca_meshJ_load_cycle.png (load per tooth pair over the cycle)")
    p.set_defaults(func=cmd_ltca)
    return p


def _ltca_payload(ex) -> dict:
    """JSON of one mesh's excitation; each key names its unit (N/um, um, rad)."""
    f = lambda x: [float(v) for v in np.asarray(x)]  # noqa: E731
    return {
        "kbar_n_per_um": float(np.asarray(ex.kbar)) / 1e6,
        "dbar_um": float(np.asarray(ex.dbar)) / UM,
        "kappa_n_per_um": [v / 1e6 for v in f(ex.kappa)],
        "delta_um": [v / UM for v in f(ex.delta)],
        "upsilon_um": [v / UM for v in f(ex.upsilon)],
        "phases_rad": {"phi": f(ex.phi), "psi": f(ex.psi), "theta": f(ex.theta)},
    }


def cmd_ltca(args) -> int:
    """``jaxgear ltca``: one mesh's excitation at the drive torque, as text or JSON."""
    from ..contact.load_distribution import check_instant  # lazy: contact model
    from ..contact.ltca import excitation_from_contact, solve_contact  # lazy: contact model

    if getattr(args, "overrides", None):
        raise ParameterError("jaxgear ltca takes --train, --torque (or --config) and the modification"
                             " options; --set does not apply")
    if args.harmonics < 0:
        raise ParameterError(f"--harmonics {args.harmonics}: must be >= 0")
    check_instant(args.instant)
    check_out_dir(args.out)
    if getattr(args, "config", None) is not None:
        who, torque, j, tag, pair, mods, fbar = _graph_mesh(args)
    else:
        who, torque, j, tag, pair, mods, fbar = _paper_mesh(args)
    solver = solver_from_args(args)
    targets = calibration_targets(args, j[1], selected=j[0])[j[0] - 1:j[0]]
    (pair,), (report,) = calibrate_pairs([pair], [mods], [fbar], targets, solver,
                                         teeth=[int(np.asarray(pair.teeth)[0])])
    sol = solve_contact(pair, mods, fbar, **solver)
    ex = excitation_from_contact(sol, args.harmonics, name=tag)
    payload = _ltca_payload(ex)
    payload.update(ltca_settings(solver), **report)
    if getattr(args, "config", None) is not None:
        payload.update(mesh=tag, internal=bool(pair.internal), force_n=float(fbar))
    text = _ltca_text(payload, who, torque, tag, mods, fbar, solver["definition"])
    if args.out:
        from ..plotting.contact import load_cycle_figure, load_map_figure  # lazy: matplotlib

        title = f"{who}, {torque:g} N m, {tag}"
        cols = {"cycle": sol.cycle, "lte_um": np.asarray(sol.loaded_te) / UM,
                "ute_um": np.asarray(sol.unloaded_te) / UM,
                "k_n_per_um": np.asarray(sol.stiffness) / 1e6}
        paths = write_all(args.out, {
            f"ltca_{tag}.csv": csv_bytes(cols),
            f"ltca_{tag}.png": figure_bytes(ltca_figure(sol, ex, title)),
            f"ltca_{tag}_load_map.png": figure_bytes(load_map_figure(sol, pair, args.instant, title)),
            f"ltca_{tag}_load_cycle.png": figure_bytes(load_cycle_figure(sol, pair, title))})
        text += "\nwrote " + ", ".join(paths)
    if args.json:
        print(json.dumps(payload))
    else:
        print(text)
    return 0


def _paper_mesh(args):
    """The paper's mesh ``--mesh`` (1 or 2) of ``--train`` at ``--torque``."""
    from ..contact.ltca import paper_gear_pair  # lazy: contact model

    if str(args.mesh) not in ("1", "2"):
        raise ParameterError(f"--mesh {args.mesh}: the paper's train has mesh 1 (g1-g2) and 2 (g3-g4);"
                             " mesh names need --config")
    train = args.train or "A"
    torque = 200.0 if args.torque is None else float(args.torque)
    if not np.isfinite(torque) or torque <= 0:
        raise ParameterError(f"--torque {torque}: the contact model needs a positive drive torque (N m)")
    j = int(args.mesh)
    mods = modifications_from_args(args, train)[j - 1]
    pairs = (paper_gear_pair(1), paper_gear_pair(2))
    rb = [np.asarray(p.base_radii) for p in pairs]
    fbar = torque / rb[0][0] if j == 1 else torque * rb[0][1] / (rb[0][0] * rb[1][0])
    return f"train {train}", torque, (j, 2), f"mesh{j}", pairs[j - 1], mods, fbar


def _graph_mesh(args):
    """Mesh ``--mesh`` (a name or a number) of the graph file ``--config``, from its tooth
    table, at its mean mesh force."""
    from ..contact.tooth_tables import pair_from_table  # lazy: contact model

    for opt in ("train", "torque"):
        if getattr(args, opt, None) is not None:
            raise ParameterError(f"--{opt} with --config: the file sets the train and its torque")
    given = [n for n in ("profile_crown", "lead_crown", "tip_relief", "tip_relief_length")
             if getattr(args, n, None) is not None]
    if given:
        raise ParameterError(f"--{given[0].replace('_', '-')} with --config: the modifications are the"
                             " mesh's [mesh.tooth] table (profile_crown_m, lead_crown_m, ...)")
    train = read_config(args.config)
    if not isinstance(train, GearTrain):
        raise ParameterError(f"--config {args.config}: a paper-form file; jaxgear ltca reads the"
                             " paper's geometry with --train, or a graph file with [mesh.tooth] tables")
    names = list(train.mesh_names)
    key = str(args.mesh)
    if key in names:
        j = names.index(key) + 1
    elif key.isdigit() and 1 <= int(key) <= len(names):
        j = int(key)
    else:
        raise ParameterError(f"--mesh {key}: {args.config} has the meshes {', '.join(names)}"
                             f" (a name, or 1..{len(names)})")
    mesh = train.meshes[j - 1]
    if mesh.tooth is None:
        raise ParameterError(f"--mesh {mesh.name}: no [mesh.tooth] table in {args.config} (its"
                             " geometry for the contact model; docs/model.md 11)")
    try:
        pair, mods = pair_from_table(mesh.teeth, mesh.tooth, mesh.internal)
    except ParameterError as err:
        raise ParameterError(f"mesh {mesh.name!r}: {err}") from None
    torque = float(np.asarray(train.motor.torque))
    fbar = float(np.asarray(train.mean_mesh_forces())[j - 1])
    if not fbar > 0:
        raise ParameterError(f"mesh {mesh.name!r}: mean mesh force {fbar:g} N; the contact model needs"
                             " a positive drive torque")
    return f"{train.name}", torque, (j, len(names)), mesh.name, pair, mods, fbar


def ltca_settings(solver: dict) -> dict:
    """The contact model's settings as JSON: the split of the loaded TE and the face model."""
    face = next(k for k, v in FACES.items() if isinstance(solver["face"], v))
    return {"definition": solver["definition"], "face": face}


def _ltca_text(d, who, torque, tag, mods, fbar, definition="tangent") -> str:
    def row(v, fmt="{:.4g}"):
        return ", ".join(fmt.format(x) for x in v)

    lines = [
        f"Tooth contact model, {who}, {torque:g} N m, {tag} (Fbar = {fbar:.1f} N):",
        f"  modifications     profile crown {float(np.asarray(mods.profile_crown_m)) / UM:g} um,"
        f" lead crown {float(np.asarray(mods.lead_crown_m)) / UM:g} um,"
        f" tip relief {float(np.asarray(mods.tip_relief_m)) / UM:g} um",
        f"  definition        {definition} (see --ltca-definition), face {d['face']} (--ltca-face)",
        f"  stiffness scale   {d['stiffness_scale']:.6g}"
        + (f" (calibrated to {d['calibrated_to_kbar_n_per_um']:g} N/um)" if "calibrated_to_kbar_n_per_um" in d
           else " (uncalibrated: the model's prediction)"),
        f"  kbar              {d['kbar_n_per_um']:.2f} N/um",
        f"  kappa (N/um)      {row(d['kappa_n_per_um'])}    phi (rad)   {row(d['phases_rad']['phi'], '{:.3f}')}",
        f"  dbar              {d['dbar_um']:.3f} um",
        f"  delta (um)        {row(d['delta_um'])}    psi (rad)   {row(d['phases_rad']['psi'], '{:.3f}')}",
        f"  upsilon (um)      {row(d['upsilon_um'])}    theta (rad) {row(d['phases_rad']['theta'], '{:.3f}')}",
    ]
    return "\n".join(lines)


def _series(rho, mean, amps, phases):
    k = np.arange(1, np.size(amps) + 1)
    ang = 2 * np.pi * np.outer(rho, k) + np.asarray(phases)
    return mean + np.cos(ang) @ np.asarray(amps)


def ltca_figure(sol, excitation, title: str = ""):
    """k, q_s and eps over one mesh cycle: the contact model's samples and the K-term series."""
    import matplotlib  # lazy: matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # lazy: matplotlib

    ex = excitation
    rho = np.asarray(sol.cycle)
    fine = np.linspace(0.0, 1.0, 401)
    eps = np.asarray(sol.unloaded_te)
    curves = (
        (np.asarray(sol.stiffness) / 1e6,
         _series(fine, float(np.asarray(ex.kbar)), np.asarray(ex.kappa), np.asarray(ex.phi)) / 1e6,
         "k (N/um)"),
        (np.asarray(sol.deflection) / UM,
         _series(fine, float(np.asarray(ex.dbar)), np.asarray(ex.delta), np.asarray(ex.psi)) / UM,
         "q_s (um)"),
        (eps / UM, _series(fine, eps.mean(), np.asarray(ex.upsilon), np.asarray(ex.theta)) / UM,
         "eps (um)"),
    )
    fig, ax = plt.subplots(3, 1, figsize=(7, 8), sharex=True, constrained_layout=True)
    for a, (y, yf, label) in zip(ax, curves):
        a.plot(rho, y, "o", ms=3, label="contact model")
        a.plot(fine, yf, "-", lw=1.0, label=f"{np.size(ex.kappa)}-term Fourier series")
        a.set_ylabel(label)
    ax[0].legend(loc="best", fontsize=8)
    ax[2].set_xlabel("mesh cycle fraction (w_m t / 2 pi)")
    if title:
        fig.suptitle(title)
    return fig


# ---- --excitation tables|ltca for the other commands ----------------------------------
def add_excitation_options(parser) -> None:
    """Add ``--excitation tables|ltca`` and the modification options to a command."""
    parser.add_argument("--excitation", choices=EXCITATIONS, default="tables",
                        help="mesh excitations from the paper's tables (default) or from the tooth"
                             " contact model at the drive torque (ltca)")
    _modification_options(parser)


def apply_excitation(system, args):
    """``system`` with both meshes from the contact model when ``--excitation ltca``.

    The load is the system's drive torque (after any ``--set torque=...``); the
    modifications are Table 3's for ``--train`` (A without a train, e.g. with
    ``--config``) overridden by explicit options. The geometry is Table 1's, so a
    system whose base radii differ from it is refused. kt is kept as built.
    """
    if getattr(args, "excitation", "tables") != "ltca":
        given = [n for n in ("profile_crown", "lead_crown", "tip_relief", "tip_relief_length",
                             "ltca_definition", "ltca_face", "calibrate_kbar", "calibrate_from")
                 if getattr(args, n, None) is not None]
        if given:
            raise ParameterError(f"--{given[0].replace('_', '-')} is an option of the tooth contact"
                                 " model: add --excitation ltca")
        return system
    from ..contact.ltca import paper_gear_pair, with_ltca_excitations  # lazy: contact model
    from ..contact.tooth_tables import table_from_pair  # lazy: contact model

    if isinstance(system, GearTrain):
        return _graph_excitation(system, args)
    radii = np.asarray(system.radii)
    if not np.allclose(radii, paper_radii(), rtol=1e-6, atol=0.0):
        raise ParameterError(f"radii = {radii} m differ from Table 1's {paper_radii()} m: the contact"
                             " model knows the Table 1 geometry only")
    torque = float(np.asarray(system.motor.torque))
    if not torque > 0:
        raise ParameterError(f"motor.torque = {torque} N m: the contact model needs a positive drive"
                             " torque")
    train = getattr(args, "train", None) if getattr(args, "config", None) is None else None
    mods = modifications_from_args(args, train)
    solver = solver_from_args(args)
    pairs = (paper_gear_pair(1), paper_gear_pair(2))
    pairs, report = calibrate_pairs(pairs, mods, system.mean_mesh_forces(),
                                    calibration_targets(args, 2), solver,
                                    teeth=[int(np.asarray(p.teeth)[0]) for p in pairs])
    args.ltca_report = dict(ltca_settings(solver),
                            meshes={f"mesh{j + 1}": r for j, r in enumerate(report)})
    # the Table 1 tooth tables with their scales, for a graph-form config file
    args.ltca_tooth = {f"m{j + 1}": table_from_pair(pairs[j], mods[j]) for j in range(2)}  # as_train's names
    args.ltca_pairs = tuple(pairs)                  # calibrated, for jaxgear sensitivity
    return with_ltca_excitations(system, mods, pairs=pairs, **solver)


def _graph_excitation(train, args):
    """Every mesh of a graph train from the contact model, each from its ``[mesh.tooth]``
    table; the calibration options take one value per mesh, in mesh order."""
    from ..contact.ltca import with_ltca_excitations  # lazy: contact model
    from ..contact.tooth_tables import mesh_pairs, table_from_pair  # lazy: contact model

    names = list(train.mesh_names)
    given = [n for n in ("profile_crown", "lead_crown", "tip_relief", "tip_relief_length")
             if getattr(args, n, None) is not None]
    if given:
        raise ParameterError(f"--{given[0].replace('_', '-')}: on the graph train {train.name!r} the"
                             " modifications are each mesh's [mesh.tooth] table (profile_crown_m,"
                             " lead_crown_m, tip_relief_m, ...)")
    pairs, mods, missing = mesh_pairs(train)
    if missing:
        raise ParameterError(f"--excitation ltca: mesh {missing[0]!r} of {train.name!r} has no"
                             " [mesh.tooth] table (its geometry for the contact model; see"
                             " docs/model.md 11 and the single-stage example)")
    torque = float(np.asarray(train.motor.torque))
    if not torque > 0:
        raise ParameterError(f"motor.torque = {torque} N m: the contact model needs a positive drive"
                             " torque")
    solver = solver_from_args(args)
    index = {m.name: j for j, m in enumerate(train.meshes)}
    forces = np.asarray(train.mean_mesh_forces())[[index[n] for n in names]]
    teeth = [int(np.asarray(pairs[n].teeth)[0]) for n in names]   # the pinion's (planet of a ring mesh)
    plist, report = calibrate_pairs([pairs[n] for n in names], [mods[n] for n in names], forces,
                                    calibration_targets(args, len(names)), solver, teeth=teeth)
    args.ltca_report = dict(ltca_settings(solver), meshes=dict(zip(names, report)))
    args.ltca_tooth = {n: table_from_pair(p, mods[n]) for n, p in zip(names, plist)}
    args.ltca_pairs = dict(zip(names, plist))       # calibrated, for jaxgear sensitivity
    args.ltca_mods = {n: mods[n] for n in names}
    return with_ltca_excitations(train, {n: mods[n] for n in names}, pairs=dict(zip(names, plist)), **solver)


def with_tooth_tables(train, tables: dict):
    """``train`` (a GearTrain) with each named mesh's ``[mesh.tooth]`` table replaced."""
    meshes = tuple(dataclasses.replace(m, tooth=tables[m.name]) if m.name in tables else m
                   for m in train.meshes)
    return eqx.tree_at(lambda t: t.meshes, train, meshes)


_TORQUE_NAMES = {"torque": "torque", "motor.torque": "torque",
                 "regen_torque": "regen_torque", "motor.regen_torque": "regen_torque"}


def build_system_with_excitation(args, build_system, **kwargs):
    """``build_system(args, **kwargs)`` then :func:`apply_excitation`, at any torque for ltca.

    The paper tabulates trains A (70, 200 N m), B and C (200 N m) only; with
    ``--excitation ltca`` and no ``--config`` the system is built at 200 N m, then its
    torques are set (``--torque`` and any ``--set torque=``/``regen_torque=``, in order)
    and the contact model computes the meshes at that torque. The ranges are checked
    on the result (:func:`jaxgear.model.params.validate`): the tables' torque band
    does not apply to excitations computed at the torque itself.
    """
    if getattr(args, "excitation", "tables") != "ltca" or getattr(args, "config", None) is not None:
        return apply_excitation(build_system(args, **kwargs), args)
    ns = argparse.Namespace(**vars(args))
    torque = 200.0 if args.torque is None else float(args.torque)
    values = {"torque": torque, "regen_torque": torque}
    ns.torque = None
    ns.overrides = []
    for item in args.overrides or []:
        name, value = parse_assignment(item)
        if name in _TORQUE_NAMES:
            values[_TORQUE_NAMES[name]] = value
        else:
            ns.overrides.append(item)
    system = build_system(ns, **kwargs)
    system = eqx.tree_at(lambda s: (s.motor.torque, s.motor.regen_torque), system,
                         (values["torque"], values["regen_torque"]))
    return validate(apply_excitation(system, args))


__all__ = ["add_ltca_command", "cmd_ltca", "add_excitation_options", "apply_excitation",
           "build_system_with_excitation", "modifications_from_args", "ltca_figure",
           "solver_from_args", "calibration_targets", "calibrate_pairs", "ltca_settings",
           "with_tooth_tables"]
