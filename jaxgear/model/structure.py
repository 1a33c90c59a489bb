"""The static structure of a gear train, from its topology and tooth counts only
(docs/model.md, sections 1-3).

:func:`_analyse` checks the graph (names, connections, one free motion) and computes, in
numpy, which bodies move, their nominal speeds per unit motor speed, the mesh orders,
the orientation of each mesh (the sign of its static force at a positive motor torque)
and the independent rows of the drive-mode and general models. A shaft to ``"housing"``
(a support) holds its body at nominal speed zero, so it enters the kinematics as a
constraint and both models' rows; a shaft to ``"ground"`` (the load end) constrains
nothing and only the general model has its row. Kinematics use
pseudo-radii proportional to the tooth counts, so the result does not depend on the
leaves (inertias, radii, stiffnesses), which stay differentiable. ``train`` below is a
:class:`jaxgear.model.graph.GearTrain`, read through its attributes: the graph module
builds on this one, so this one does not import it.
"""

from __future__ import annotations

from fractions import Fraction

import equinox as eqx
import numpy as np

from .._errors import ParameterError
from .parts import GROUND, HELD, HOUSING, _mesh_terms, _shaft_terms


class _Structure(eqx.Module):
    """Static structure of a train: computed from topology and tooth counts only."""

    bodies: tuple = eqx.field(static=True)        # names of the moving bodies
    speed: tuple = eqx.field(static=True)         # nominal speed of each body / motor speed
    orientation: tuple = eqx.field(static=True)   # +1/-1 per mesh
    orders: tuple = eqx.field(static=True)        # mesh orders (Fraction) per motor revolution
    rows_free: tuple = eqx.field(static=True)     # independent rows, drive-mode model
    rows_grounded: tuple = eqx.field(static=True)  # independent rows, general model


def _analyse(train) -> _Structure:
    """Check the graph and compute its static structure (ParameterError on a bad graph)."""
    names = [b.name for b in train.bodies]
    where = "gear train"
    for kind, items in (("body", train.bodies), ("mesh", train.meshes), ("shaft", train.shafts)):
        seen = set()
        for it in items:
            if it.name in seen:
                raise ParameterError(f"{kind} name {it.name!r} is used twice")
            if it.name in HELD:
                raise ParameterError(f"{kind} name {it.name!r} is reserved for the fixed frame")
            seen.add(it.name)
    if not train.bodies:
        raise ParameterError(f"{where}: no [[body]]")
    if not train.meshes and not train.shafts:
        raise ParameterError(f"{where}: no [[mesh]] or [[shaft]] joins the bodies")
    known = set(names) | set(HELD)
    for m in train.meshes:
        for b in m.bodies + ((m.carrier,) if m.carrier is not None else ()):
            if b not in known:
                raise ParameterError(f"mesh.{m.name}: unknown body {b!r} (bodies: {', '.join(names)})")
    for s in train.shafts:
        for b in s.bodies:
            if b not in known:
                raise ParameterError(f"shaft.{s.name}: unknown body {b!r} (bodies: {', '.join(names)})")
    if train.motor_body not in names:
        raise ParameterError(f"motor.body = {train.motor_body!r}: not a body (bodies: {', '.join(names)})")
    if train.load_body is not None and train.load_body not in names:
        raise ParameterError(f"load.body = {train.load_body!r}: not a body (bodies: {', '.join(names)})")
    if train.load_body is None and not any(s.bodies[1] == GROUND for s in train.shafts):
        raise ParameterError(f"{where}: nothing carries the load: give a [load] body or a shaft to ground"
                             + (" (a shaft to 'housing' is a support, which holds its body still and"
                                " carries no load)" if any(s.support for s in train.shafts) else ""))
    connected = set()
    for m in train.meshes:
        connected |= set(m.bodies) | ({m.carrier} if m.carrier else set())
    for s in train.shafts:
        connected |= set(s.bodies)
    for n in names:
        if n not in connected:
            raise ParameterError(f"body.{n}: connected to nothing (no mesh or shaft names it)")

    # kinematics from tooth counts: pseudo-radii proportional to Z
    nb = len(names)
    idx = {n: i for i, n in enumerate(names)}

    def pseudo(m):
        r = [float(m.teeth[0]), float(m.teeth[1])]
        return _mesh_terms(m, r, (r[0] - r[1]) if m.internal else (r[0] + r[1]))

    kin, joins = [], []
    for m in train.meshes:
        row = np.zeros(nb)
        for b, v in pseudo(m):
            if b not in HELD:
                row[idx[b]] += v
        kin.append(row)
        joins.append(f"mesh.{m.name}")
    for s in train.shafts:
        if not s.to_ground:                     # body-body shafts and supports to the housing
            row = np.zeros(nb)
            for b, v in _shaft_terms(s):
                row[idx[b]] += v
            kin.append(row)
            joins.append(f"shaft.{s.name}")
    kin = np.array(kin).reshape(-1, nb)
    null = _null_space(kin)
    if null.shape[1] == 0:
        # the first mesh or shaft (in file order) after which nothing can turn
        last = next(i for i in range(1, kin.shape[0] + 1) if _null_space(kin[:i]).shape[1] == 0)
        raise ParameterError(f"{where}: the train cannot turn: with {joins[last - 1]} its meshes and shafts"
                             " over-constrain the kinematics (check the tooth counts around each loop"
                             " and the bodies each mesh and shaft joins)")
    if null.shape[1] > 1:
        apart = _apart_from(train, train.motor_body)
        free = (f": bodies {', '.join(apart)} do not turn with the motor's body {train.motor_body!r}"
                " (join them to it by a mesh or shaft)" if apart else
                ": hold a member (name 'ground' or 'housing'), e.g. a planetary stage's ring or carrier,"
                " or support it by a shaft to 'housing' (a shaft to 'ground' is the load end and"
                " holds nothing)")
        raise ParameterError(f"{where}: the train has {null.shape[1]} independent motions{free}; one"
                             " motion must remain")
    if abs(null[idx[train.motor_body], 0]) < 1e-9 * np.max(np.abs(null[:, 0])):
        held, refs = [], set()
        for m in train.meshes:
            if set(HELD) & set(m.bodies + (m.carrier,)):
                held.append(m.name)
                refs |= set(HELD) & set(m.bodies + (m.carrier,))
        for s in train.shafts:
            if s.support:
                held.append(s.name)
                refs.add(HOUSING)
        to = " and ".join("the housing" if r == HOUSING else r for r in HELD if r in refs)
        raise ParameterError(f"motor.body = {train.motor_body!r}: it cannot turn: the train's one motion"
                             " leaves the motor's body still"
                             + (f" (held through {', '.join(held)}, to {to})" if held else ""))
    u = null[:, 0] / null[idx[train.motor_body], 0]
    for s in train.shafts:
        if s.support:
            u[idx[s.bodies[0]]] = 0.0           # held still by its support: exactly, not to rounding
    if train.load_body is not None and abs(u[idx[train.load_body]]) < 1e-12:
        raise ParameterError(f"load.body = {train.load_body!r}: it does not turn with the motor")
    for s in train.shafts:
        if s.to_ground and abs(u[idx[s.bodies[0]]]) < 1e-12:
            raise ParameterError(
                f"shaft.{s.name}.bodies = {list(s.bodies)}: body {s.bodies[0]!r} is held still (nominal"
                " speed 0), but a shaft to 'ground' is the load end, which turns with the train; a support"
                " of a still body goes to 'housing'")
    speed = tuple(float(x) for x in u)

    def rel(b, carrier):
        ub = 0.0 if b in HELD else u[idx[b]]
        uc = 0.0 if carrier is None or carrier in HELD else u[idx[carrier]]
        return ub - uc

    orders = []
    for m in train.meshes:
        o = Fraction(m.teeth[0]) * Fraction(abs(rel(m.bodies[0], m.carrier))).limit_denominator(10 ** 6)
        if o == 0:
            o = Fraction(m.teeth[1]) * Fraction(abs(rel(m.bodies[1], m.carrier))).limit_denominator(10 ** 6)
        if o == 0:
            raise ParameterError(f"mesh.{m.name}: its gears do not turn relative to each other")
        orders.append(o)

    # orientation: the sign of each mesh's static force at a positive motor torque
    orient = _static_signs(train, kin, idx, pseudo)
    rows_free = _independent_rows(train, idx, pseudo, grounded=False)
    rows_grounded = _independent_rows(train, idx, pseudo, grounded=True)
    return _Structure(bodies=tuple(names), speed=speed, orientation=orient, orders=tuple(orders),
                      rows_free=rows_free, rows_grounded=rows_grounded)


def _apart_from(train, body: str) -> list:
    """The bodies no chain of meshes and shafts between bodies joins to ``body``."""
    links = {b.name: set() for b in train.bodies}
    for m in train.meshes:
        members = [b for b in m.bodies + ((m.carrier,) if m.carrier else ()) if b not in HELD]
        for a in members:
            links[a] |= set(members) - {a}
    for s in train.shafts:
        if s.bodies[1] not in HELD:
            links[s.bodies[0]].add(s.bodies[1])
            links[s.bodies[1]].add(s.bodies[0])
    seen, todo = {body}, [body]
    while todo:
        for b in links[todo.pop()] - seen:
            seen.add(b)
            todo.append(b)
    return [b.name for b in train.bodies if b.name not in seen]


def _null_space(a, rtol=1e-10):
    if a.shape[0] == 0:
        return np.eye(a.shape[1])
    _, s, vt = np.linalg.svd(a)
    tol = rtol * (s[0] if s.size else 1.0)
    rank = int(np.sum(s > tol))
    return vt[rank:].T


def _pseudo_rows(train, idx, pseudo, grounded, signs=None):
    """Rows of [meshes; shafts] with the pseudo-radii: the general model's every shaft, the
    drive-mode model's all but those to ground (the supports to the housing stay)."""
    nb = len(idx)
    rows = []
    for j, m in enumerate(train.meshes):
        row = np.zeros(nb)
        for b, v in pseudo(m):
            if b not in HELD:
                row[idx[b]] += v
        rows.append(row * (1.0 if signs is None else signs[j]))
    for s in train.shafts:
        if grounded or not s.to_ground:
            row = np.zeros(nb)
            for b, v in _shaft_terms(s):
                row[idx[b]] += v
            rows.append(row)
    return np.array(rows).reshape(-1, nb)


def _independent_rows(train, idx, pseudo, grounded):
    """Greedy choice of linearly independent rows of [meshes; shafts] (indices)."""
    r = _pseudo_rows(train, idx, pseudo, grounded)
    chosen, basis = [], np.zeros((0, r.shape[1]))
    for i in range(r.shape[0]):
        trial = np.vstack([basis, r[i]])
        if np.linalg.matrix_rank(trial, tol=1e-9 * max(1.0, np.abs(trial).max())) > basis.shape[0]:
            chosen.append(i)
            basis = trial
    need = len(idx) - (0 if grounded else 1)
    if grounded and len(chosen) < need:
        if not train.has_ground_shaft():
            return tuple(chosen)          # the general model is unavailable; refused when used
        raise ParameterError("gear train: the general model leaves a free rotation; add a shaft to ground")
    return tuple(chosen)


def _static_signs(train, kin, idx, pseudo):
    """+1/-1 per mesh: the sign of its static force at a positive motor torque."""
    grounded = train.load_body is None
    r = _pseudo_rows(train, idx, pseudo, grounded)
    nb = len(idx)
    k = np.ones(r.shape[0])
    kmat = r.T @ (k[:, None] * r)
    f = np.zeros(nb)
    f[idx[train.motor_body]] = 1.0
    if not grounded:
        u = _null_space(kin)[:, 0]
        u = u / u[idx[train.motor_body]]
        f[idx[train.load_body]] -= 1.0 / u[idx[train.load_body]]
    phi = np.linalg.lstsq(kmat, f, rcond=None)[0]
    forces = k * (r @ phi)
    signs = []
    for j, m in enumerate(train.meshes):
        fj = forces[j]
        if abs(fj) < 1e-9 * max(1.0, np.abs(forces).max()):
            raise ParameterError(f"mesh.{m.name}: carries no mean load from the motor")
        signs.append(1.0 if fj > 0 else -1.0)
    return tuple(signs)
