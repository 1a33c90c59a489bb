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
import json

import numpy as np

from .._errors import ParameterError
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
    g.add_argument("--ltca-definition", choices=["secant", "tangent"], default=None,
                   help="how the loaded TE splits into unloaded TE and deflection: secant (default:"
                        " eps = TE at vanishing load, k = Fbar/(delta - eps)) or tangent (k = dF/d"
                        " delta, the small-vibration stiffness; q_s = Fbar/k, eps = delta - q_s)")


def modifications_from_args(args, train: str | None = None) -> tuple[Modifications, Modifications]:
    """(mesh 1, mesh 2) :class:`Modifications`: Table 3's for the train, then explicit options."""
    from ..contact.ltca import Modifications, table3_modifications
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
                    " at the given torque; prints kbar, dbar and the Fourier terms (Eqs. 3b-3d).")
    common(p)
    _modification_options(p)
    p.add_argument("--mesh", type=int, choices=[1, 2], default=1, help="mesh 1 (g1-g2) or 2 (g3-g4)")
    p.add_argument("--harmonics", type=int, default=3, help="Fourier terms K (default 3)")
    p.add_argument("--out", metavar="DIR", help="write ltca_meshJ.png and ltca_meshJ.csv here")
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
    from ..contact.ltca import excitation_from_contact, paper_gear_pair, solve_contact
    if getattr(args, "config", None) is not None:
        raise ParameterError("jaxgear ltca works on the paper's Table 1 geometry: --config does not"
                             " apply (use --train and --torque)")
    if getattr(args, "overrides", None):
        raise ParameterError("jaxgear ltca takes --train, --torque and the modification options;"
                             " --set does not apply")
    if args.harmonics < 0:
        raise ParameterError(f"--harmonics {args.harmonics}: must be >= 0")
    from .common import check_out_dir

    check_out_dir(args.out)
    train = args.train or "A"
    torque = 200.0 if args.torque is None else float(args.torque)
    if not np.isfinite(torque) or torque <= 0:
        raise ParameterError(f"--torque {torque}: the contact model needs a positive drive torque (N m)")
    j = args.mesh
    mods = modifications_from_args(args, train)[j - 1]
    pairs = (paper_gear_pair(1), paper_gear_pair(2))
    rb = [np.asarray(p.base_radii) for p in pairs]
    fbar = torque / rb[0][0] if j == 1 else torque * rb[0][1] / (rb[0][0] * rb[1][0])
    sol = solve_contact(pairs[j - 1], mods, fbar, definition=args.ltca_definition or "secant")
    ex = excitation_from_contact(sol, args.harmonics, name=f"mesh{j}")
    payload = _ltca_payload(ex)
    text = _ltca_text(payload, train, torque, j, mods, fbar, args.ltca_definition or "secant")
    if args.out:
        from ..output import csv_bytes, figure_bytes, write_all

        fig = ltca_figure(sol, ex, f"train {train}, {torque:g} N m, mesh {j}")
        cols = {"cycle": sol.cycle, "lte_um": np.asarray(sol.loaded_te) / UM,
                "ute_um": np.asarray(sol.unloaded_te) / UM,
                "k_n_per_um": np.asarray(sol.stiffness) / 1e6}
        paths = write_all(args.out, {f"ltca_mesh{j}.csv": csv_bytes(cols),
                                     f"ltca_mesh{j}.png": figure_bytes(fig)})
        text += "\nwrote " + ", ".join(paths)
    if args.json:
        print(json.dumps(payload))
    else:
        print(text)
    return 0


def _ltca_text(d, train, torque, j, mods, fbar, definition="secant") -> str:
    def row(v, fmt="{:.4g}"):
        return ", ".join(fmt.format(x) for x in v)

    lines = [
        f"Tooth contact model, train {train}, {torque:g} N m, mesh {j} (Fbar = {fbar:.1f} N):",
        f"  modifications     profile crown {float(np.asarray(mods.profile_crown_m)) / UM:g} um,"
        f" lead crown {float(np.asarray(mods.lead_crown_m)) / UM:g} um,"
        f" tip relief {float(np.asarray(mods.tip_relief_m)) / UM:g} um",
        f"  definition        {definition} (see --ltca-definition)",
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
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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
    from ..contact.ltca import with_ltca_excitations
    if getattr(args, "excitation", "tables") != "ltca":
        if any(getattr(args, n, None) is not None for n in
               ("profile_crown", "lead_crown", "tip_relief", "tip_relief_length", "ltca_definition")):
            raise ParameterError("the tooth modification options and --ltca-definition need --excitation ltca")
        return system
    from ..model.graph import GearTrain
    from ..model.presets import paper_radii

    if isinstance(system, GearTrain):
        raise ParameterError(
            f"--excitation ltca: the command line knows the tooth geometry of the paper's train"
            f" only, and {system.name!r} is another graph; give each mesh its GearPair through the"
            " Python API (jaxgear.with_ltca_excitations(train, pairs={mesh: GearPair, ...}))")
    radii = np.asarray(system.radii)
    if not np.allclose(radii, paper_radii(), rtol=1e-6, atol=0.0):
        raise ParameterError(f"radii = {radii} m differ from Table 1's {paper_radii()} m: the contact"
                             " model knows the Table 1 geometry only")
    torque = float(np.asarray(system.motor.torque))
    if not torque > 0:
        raise ParameterError(f"motor.torque = {torque} N m: the contact model needs a positive drive"
                             " torque")
    train = getattr(args, "train", None) if getattr(args, "config", None) is None else None
    return with_ltca_excitations(system, modifications_from_args(args, train),
                                 definition=getattr(args, "ltca_definition", None) or "secant")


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
    import equinox as eqx

    from ..config import _parse_assignment
    from ..model.params import validate

    ns = argparse.Namespace(**vars(args))
    torque = 200.0 if args.torque is None else float(args.torque)
    values = {"torque": torque, "regen_torque": torque}
    ns.torque = None
    ns.overrides = []
    for item in args.overrides or []:
        name, value = _parse_assignment(item)
        if name in _TORQUE_NAMES:
            values[_TORQUE_NAMES[name]] = value
        else:
            ns.overrides.append(item)
    system = build_system(ns, **kwargs)
    system = eqx.tree_at(lambda s: (s.motor.torque, s.motor.regen_torque), system,
                         (values["torque"], values["regen_torque"]))
    return validate(apply_excitation(system, args))


__all__ = ["add_ltca_command", "cmd_ltca", "add_excitation_options", "apply_excitation",
           "build_system_with_excitation", "modifications_from_args", "ltca_figure"]
