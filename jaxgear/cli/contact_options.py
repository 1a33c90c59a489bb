"""Command-line options of the tooth contact model shared by ``jaxgear ltca`` and
``--excitation ltca`` (:mod:`jaxgear.cli.excitation`): the tooth modifications (um on the
command line), the solver settings, the calibration of the mean stiffness to a target.
"""

from __future__ import annotations

import argparse

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError
from ..contact.face import FACES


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

def ltca_settings(solver: dict) -> dict:
    """The contact model's settings as JSON: the split of the loaded TE and the face model."""
    face = next(k for k, v in FACES.items() if isinstance(solver["face"], v))
    return {"definition": solver["definition"], "face": face}



