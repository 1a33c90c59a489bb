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

import json

import numpy as np

from .._errors import ParameterError
from ..io.config_files import read_config
from ..io.files import check_out_dir
from ..io.output import csv_bytes, figure_bytes, write_all
from ..model.graph import GearTrain
from .contact_options import (EXCITATIONS, UM, _modification_options, calibrate_pairs,  # noqa: F401
                              calibration_targets, ltca_settings, modifications_from_args,
                              solver_from_args)
from .excitation import (add_excitation_options, apply_excitation,  # noqa: F401  (importable from here)
                         build_system_with_excitation, with_tooth_tables)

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



__all__ = ["add_ltca_command", "cmd_ltca", "add_excitation_options", "apply_excitation",
           "build_system_with_excitation", "modifications_from_args", "ltca_figure",
           "solver_from_args", "calibration_targets", "calibrate_pairs", "ltca_settings",
           "with_tooth_tables"]
