"""``--excitation tables|ltca`` for the commands other than ``jaxgear ltca``: both meshes'
excitations from the tooth contact model at the drive torque (:func:`apply_excitation`,
or :func:`build_system_with_excitation`, which also allows torques the paper does not
tabulate).
"""

from __future__ import annotations

import argparse
import dataclasses

import equinox as eqx
import numpy as np

from .._errors import ParameterError
from ..io.overrides import parse_assignment
from ..model.graph import GearTrain
from ..model.params import validate
from ..model.presets import paper_radii

from .contact_options import (EXCITATIONS, _modification_options, calibrate_pairs,
                              calibration_targets, ltca_settings, modifications_from_args,
                              solver_from_args)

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


