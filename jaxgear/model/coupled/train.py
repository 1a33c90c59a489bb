"""A coupled lateral-torsional-axial gear train and the matrices of its linear model
(docs/coupled.md, section 4).

The degrees of freedom are the six of every node of every shaft
(:data:`jaxgear.model.coupled.beam.NODE_DOFS`), shaft by shaft in the order given. About
the static equilibrium with every mesh in drive-flank contact at its mean stiffness:

    M u'' + (C + Omega G) u' + K u = f,
    M = sum of elements + discs and gears (m, m, m, Id, Id, Ip on the node),
    K = K_shafts + K_bearings + sum_j kbar_j v_j v_j^T,
    C = alpha M + beta (K_shafts + sum_j kbar_j v_j v_j^T) + C_bearings,
    G = sum over shafts of rho_r G_shaft + the discs' Ip terms, rho_r the shaft's speed
        over the motor shaft's (signed: an external mesh turns the other way),

with ``v_j`` the deflection row of mesh j (:func:`jaxgear.model.coupled.mesh_geometry.mesh_row`)
and ``Omega`` the motor shaft's speed (rad/s). The torsional model's Rayleigh damping is
kept (``alpha``, ``beta``), and a bearing adds its own damping.
"""

from __future__ import annotations

from fractions import Fraction

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from ..._errors import ParameterError, check_nonnegative
from ..leaves import _leaf
from ..motor import Motor
from .beam import NODE_DOFS, element_matrices
from .mesh_geometry import line_of_action, mesh_row
from .parts import Disc, Gear, ShaftLine

N_DOF = len(NODE_DOFS)

#: The kind of each node DOF for the energy shares of a mode.
DOF_KIND = {"x": "lateral", "y": "lateral", "z": "axial", "tx": "tilt", "ty": "tilt", "phi": "torsional"}


class CoupledTrain(eqx.Module):
    """A gear train on flexible shafts and bearings.

    Attributes:
        rotors: tuple of :class:`ShaftLine`.
        bodies: tuple of :class:`Disc` and :class:`Gear`.
        bearings: tuple of :class:`Bearing`.
        meshes: tuple of :class:`GearMesh`.
        motor: :class:`jaxgear.Motor` (mean torque N m; ripple at order ze).
        motor_body: the gear or disc the motor drives (static).
        load_body: the gear or disc that takes the balanced output torque (static).
        alpha: Rayleigh mass-proportional damping (1/s). beta: stiffness-proportional (s).
        name: a label (static).
    """

    rotors: tuple
    bodies: tuple
    bearings: tuple
    meshes: tuple
    motor: Motor
    motor_body: str = eqx.field(static=True)
    load_body: str | None = eqx.field(static=True)
    alpha: float = eqx.field(converter=_leaf)
    beta: float = eqx.field(converter=_leaf)
    name: str = eqx.field(static=True)
    ratios: tuple = eqx.field(static=True)

    def __init__(self, rotors, bodies, bearings, meshes, motor, motor_body, load_body=None,
                 alpha=0.0, beta=0.0, name="coupled gear train"):
        self.rotors = tuple(rotors)
        self.bodies = tuple(bodies)
        self.bearings = tuple(bearings)
        self.meshes = tuple(meshes)
        self.motor = motor
        self.motor_body = motor_body
        self.load_body = load_body
        self.alpha = alpha
        self.beta = beta
        self.name = name
        _check_names(self)
        self.ratios = _speed_ratios(self)

    def __check_init__(self):
        check_nonnegative("damping.alpha", self.alpha, "1/s")
        check_nonnegative("damping.beta", self.beta, "s")

    # ---- lookups ------------------------------------------------------------------
    @property
    def n_dof(self) -> int:
        return N_DOF * sum(r.n_nodes for r in self.rotors)

    def rotor(self, name) -> ShaftLine:
        return {r.name: r for r in self.rotors}[name]

    def body(self, name):
        return {b.name: b for b in self.bodies}[name]

    def node_offset(self, rotor: str, node: int) -> int:
        """Index of the first DOF (x) of ``node`` of shaft ``rotor`` in the global vector."""
        off = 0
        for r in self.rotors:
            if r.name == rotor:
                return off + N_DOF * node
            off += N_DOF * r.n_nodes
        raise KeyError(rotor)

    def dof_labels(self) -> list[tuple[str, int, str]]:
        """(shaft, node, dof) of every global DOF, in order."""
        return [(r.name, i, d) for r in self.rotors for i in range(r.n_nodes) for d in NODE_DOFS]

    def speed_ratio(self, rotor: str) -> float:
        """Signed speed of shaft ``rotor`` over the motor shaft's (an external mesh flips it)."""
        return dict(self.ratios)[rotor]

    def positions_z(self, rotor: str):
        """Axial positions of the nodes of ``rotor`` in the housing (m)."""
        r = self.rotor(rotor)
        return r.z0 + r.stations

    # ---- matrices -----------------------------------------------------------------
    def shaft_matrices(self):
        """(M, K, G) of the shaft elements alone, each (n_dof, n_dof); G per rad/s of the
        motor shaft (each shaft's spin ratio applied)."""
        n = self.n_dof
        cols = {k: [] for k in ("length", "do", "di", "rho", "e", "g", "ratio", "base")}
        for r in self.rotors:
            mats = r.materials()
            cols["length"].append(jnp.diff(r.stations))
            cols["do"].append(r.outer_diameter)
            cols["di"].append(r.inner_diameter)
            cols["rho"].append(jnp.stack([mt.density for mt in mats]))
            cols["e"].append(jnp.stack([mt.young for mt in mats]))
            cols["g"].append(jnp.stack([mt.shear for mt in mats]))
            cols["ratio"].append(np.full(len(mats), self.speed_ratio(r.name)))
            cols["base"].append(self.node_offset(r.name, 0) + N_DOF * np.arange(len(mats)))
        c = {k: jnp.concatenate(v) if k not in ("ratio", "base") else np.concatenate(v) for k, v in cols.items()}
        me, ke, ge = element_matrices(c["length"], c["do"], c["di"], c["rho"], c["e"], c["g"])
        idx = c["base"][:, None] + np.arange(2 * N_DOF)[None, :]
        rows, cols_ = idx[:, :, None], idx[:, None, :]
        zero = jnp.zeros((n, n))
        return (zero.at[rows, cols_].add(me), zero.at[rows, cols_].add(ke),
                zero.at[rows, cols_].add(jnp.asarray(c["ratio"])[:, None, None] * ge))

    def body_matrices(self):
        """(M, G) of the discs and gears (rigid bodies on their nodes)."""
        n = self.n_dof
        if not self.bodies:
            return jnp.zeros((n, n)), jnp.zeros((n, n))
        o = np.array([self.node_offset(b.rotor, b.node) for b in self.bodies])
        diag = jnp.stack([jnp.stack([b.mass, b.mass, b.mass, b.diametral, b.diametral, b.polar])
                          for b in self.bodies])
        idx = o[:, None] + np.arange(N_DOF)[None, :]
        m = jnp.zeros((n, n)).at[idx, idx].add(diag)
        w = jnp.stack([self.speed_ratio(b.rotor) * b.polar for b in self.bodies])
        g = jnp.zeros((n, n)).at[o + 3, o + 4].add(w).at[o + 4, o + 3].add(-w)
        return m, g

    def bearing_matrices(self):
        """(K, C) of the bearings to the housing."""
        n = self.n_dof
        o = np.array([self.node_offset(b.rotor, b.node) for b in self.bearings])
        idx = o[:, None] + np.arange(N_DOF)[None, :]
        rows, cols = idx[:, :, None], idx[:, None, :]
        k = jnp.zeros((n, n)).at[rows, cols].add(jnp.stack([b.stiffness for b in self.bearings]))
        c = jnp.zeros((n, n)).at[rows, cols].add(jnp.stack([b.damping for b in self.bearings]))
        return k, c

    def mesh_rows(self):
        """The deflection rows ``v_j`` of the meshes (drive flank), shape (meshes, n_dof):
        ``q_j = v_j . u`` (:mod:`jaxgear.model.coupled.mesh_geometry`)."""
        rows = []
        for mesh in self.meshes:
            g1, g2 = (self.body(n) for n in mesh.gears)
            r1, r2 = self.rotor(g1.rotor), self.rotor(g2.rotor)
            sense = 1.0 if self.speed_ratio(g1.rotor) > 0 else -1.0
            a, d1, d2 = line_of_action(r1.position, r2.position, mesh.pressure_angle, mesh.helix_angle,
                                       mesh.hand, sense)
            v1, v2 = mesh_row(a, d1, d2, g1.base_radius, g2.base_radius)
            row = jnp.zeros(self.n_dof)
            o1, o2 = self.node_offset(g1.rotor, g1.node), self.node_offset(g2.rotor, g2.node)
            row = row.at[o1:o1 + N_DOF].add(v1).at[o2:o2 + N_DOF].add(v2)
            rows.append(row)
        return jnp.stack(rows) if rows else jnp.zeros((0, self.n_dof))

    def kbar(self):
        return jnp.stack([m.kbar for m in self.meshes]) if self.meshes else jnp.zeros(0)

    def matrices(self):
        """(M, K, C, G) of the linear model about the static equilibrium (module docstring);
        G per rad/s of the motor shaft."""
        ms, ks, gs = self.shaft_matrices()
        mb, gb = self.body_matrices()
        kb, cb = self.bearing_matrices()
        v = self.mesh_rows()
        km = v.T @ (self.kbar()[:, None] * v)
        m = ms + mb
        return m, ks + kb + km, self.alpha * m + self.beta * (ks + km) + cb, gs + gb

    def torque_vector(self, torque):
        """The static load: ``torque`` (N m) about the axis on the motor body, and the
        balanced output torque against it on the load body (drive mode), shape (n_dof,)."""
        f = jnp.zeros(self.n_dof)
        mb = self.body(self.motor_body)
        f = f.at[self.node_offset(mb.rotor, mb.node) + 5].add(torque * self.speed_ratio(mb.rotor))
        if self.load_body is not None:
            lb = self.body(self.load_body)
            ratio = self.speed_ratio(lb.rotor)
            f = f.at[self.node_offset(lb.rotor, lb.node) + 5].add(-torque / ratio)
        return f


def _check_names(t: CoupledTrain):
    seen = {}
    for kind, items in (("rotor", t.rotors), ("body", t.bodies), ("bearing", t.bearings), ("mesh", t.meshes)):
        for it in items:
            if it.name in seen.get(kind, set()):
                raise ParameterError(f"{kind}.{it.name}: the name is used twice")
            seen.setdefault(kind, set()).add(it.name)
    if not t.rotors:
        raise ParameterError(f"{t.name}: a coupled train needs at least one [[rotor]]")
    rotors = {r.name: r for r in t.rotors}
    for kind, items in (("body", t.bodies), ("bearing", t.bearings)):
        for it in items:
            label = f"{'gear' if isinstance(it, Gear) else 'disc' if isinstance(it, Disc) else kind}.{it.name}"
            if it.rotor not in rotors:
                raise ParameterError(f"{label}.rotor = {it.rotor!r}: no such shaft (shafts:"
                                     f" {', '.join(rotors)})")
            n = rotors[it.rotor].n_nodes
            if it.node >= n:
                raise ParameterError(f"{label}.node = {it.node}: shaft {it.rotor!r} has nodes 0 to {n - 1}"
                                     " (the node is off its shaft)")
    for r in t.rotors:
        if not any(b.rotor == r.name for b in t.bearings):
            raise ParameterError(f"rotor.{r.name} has no bearing: its lateral motion would be"
                                 " unrestrained (give it at least one [[bearing]])")
    bodies = {b.name: b for b in t.bodies}
    for m in t.meshes:
        for g in m.gears:
            if g not in bodies or not isinstance(bodies[g], Gear):
                gears = [b.name for b in t.bodies if isinstance(b, Gear)]
                raise ParameterError(f"mesh.{m.name}.gears: {g!r} is not a gear (gears: {', '.join(gears)})")
        g1, g2 = (bodies[g] for g in m.gears)
        if g1.rotor == g2.rotor:
            raise ParameterError(f"mesh.{m.name}: both gears sit on shaft {g1.rotor!r}")
    for role, name in (("motor.body", t.motor_body), ("load.body", t.load_body)):
        if name is not None and name not in bodies:
            raise ParameterError(f"{role} = {name!r}: no such gear or disc (bodies: {', '.join(bodies)})")


def _speed_ratios(t: CoupledTrain) -> tuple:
    """(shaft, signed speed ratio to the motor shaft) from the tooth counts; every shaft
    must be reached from the motor's through the meshes, each mesh's driver first."""
    bodies = {b.name: b for b in t.bodies}
    start = bodies[t.motor_body].rotor
    ratio = {start: Fraction(1)}
    depth = {start: 0}
    frontier = [start]
    while frontier:
        nxt = []
        for r in frontier:
            for m in t.meshes:
                g1, g2 = (bodies[g] for g in m.gears)
                for a, b in ((g1, g2), (g2, g1)):
                    if a.rotor != r:
                        continue
                    value = -ratio[r] * Fraction(a.teeth, b.teeth)
                    if b.rotor in ratio:
                        if ratio[b.rotor] != value:
                            raise ParameterError(f"mesh.{m.name}: shaft {b.rotor!r} would turn at"
                                                 f" {float(value):.6g} and {float(ratio[b.rotor]):.6g}"
                                                 " times the motor speed (a locked loop of meshes)")
                        continue
                    ratio[b.rotor] = value
                    depth[b.rotor] = depth[r] + 1
                    nxt.append(b.rotor)
        frontier = nxt
    for r in t.rotors:
        if r.name not in ratio:
            raise ParameterError(f"rotor.{r.name}: no mesh connects it to the motor's shaft"
                                 f" {start!r}, so its speed is unknown")
    for m in t.meshes:
        g1, g2 = (bodies[g] for g in m.gears)
        if depth[g1.rotor] > depth[g2.rotor]:
            raise ParameterError(f"mesh.{m.name}.gears = {list(m.gears)!r}: the first gear must be the"
                                 f" driver (nearer the motor); give [{m.gears[1]!r}, {m.gears[0]!r}]")
    return tuple((r.name, float(ratio[r.name])) for r in t.rotors)
