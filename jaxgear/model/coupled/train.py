"""A coupled lateral-torsional-axial gear train and the matrices of its linear model
(docs/coupled.md, section 4).

The degrees of freedom are the six of every node of every shaft
(:data:`jaxgear.model.coupled.beam.NODE_DOFS`), shaft by shaft in the order given. About
the static equilibrium with every mesh in drive-flank contact at its mean stiffness:

    M u'' + (C + Omega G) u' + K u = f,
    M = sum of elements + discs and gears (m, m, m, Id, Id, Ip on the node),
    K = K_shafts + K_bearings + sum_j kbar_j v_j v_j^T,
    C = alpha M + beta K + C_bearings,
    G = sum over shafts of rho_r G_shaft + the discs' Ip terms, rho_r the shaft's speed
        over the motor shaft's (signed: an external mesh turns the other way),

with ``v_j`` the deflection row of mesh j (:func:`jaxgear.model.coupled.mesh_geometry.mesh_row`)
and ``Omega`` the motor shaft's speed (rad/s). The torsional model's Rayleigh damping is
kept (``alpha``, ``beta`` on the whole K: the mesh dampers ``beta kbar_j`` of the torsional
model, and the same proportion on the shafts and bearings), and a bearing adds its own.
"""

from __future__ import annotations

from fractions import Fraction

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..._errors import ParameterError, _traced, check_nonnegative, check_positive
from ..leaves import _leaf
from ..motor import Motor
from ..rational import rational_gcd
from .beam import NODE_DOFS, element_matrices
from .blocks import frequencies as _frequencies
from .blocks import structure_blocks
from .form import coupled_form
from .mesh_geometry import line_of_action, mesh_row
from .parts import Disc, Gear, ShaftLine
from .statics import static_mesh_forces

N_DOF = len(NODE_DOFS)

#: Default highest mode kept in the time integration (Hz): :mod:`jaxgear.model.coupled.form`.
DEFAULT_CUTOFF_HZ = 20000.0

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
        driveline_stiffness: the general (3-DOF) model's load path (N m/rad), or None: a
            torsional spring from the load body's rotation to the vehicle, which follows
            its nominal motion (the paper's kt, docs/model.md 3), damped by ``beta`` times
            it as the torsional model's shaft is. The drive-mode models leave it out (the
            balanced torque on ``load_body`` stands for it, paper Eqs. 6-7); the transients
            (:func:`jaxgear.run_transient`) need it.
        alpha: Rayleigh mass-proportional damping (1/s). beta: stiffness-proportional (s).
        name: a label (static).
        modal_cutoff_hz: the time integration keeps the elastic modes below this frequency
            (Hz; default 20 kHz; :mod:`jaxgear.model.coupled.form`) (static).
        rigid_count, structure_count, modal_count: the rigid-body motions of the whole
            train (below 1 Hz), the modes of the structure without its meshes below the
            cutoff (its shafts' free rotations among them) and the modal coordinates of the
            time integration (the difference), counted when the train is built (static: a
            design change under ``jax.grad`` keeps the same numbers).
        grounded_counts: (rigid, kept) of the general model, with the driveline spring in
            place (None without one; static).
        free_count: the free motions of the structure without its meshes (below 1 Hz: each
            shaft's rotation, an axial motion no bearing holds; static). Less the rigid
            motions of the whole, they are the zero-frequency cluster of the modal
            coordinates, whose gauge :func:`jaxgear.model.coupled.form.canonical_gauge` fixes.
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
    driveline_stiffness: float | None = eqx.field(converter=_leaf)
    name: str = eqx.field(static=True)
    modal_cutoff_hz: float = eqx.field(static=True)
    ratios: tuple = eqx.field(static=True)
    rigid_count: int = eqx.field(static=True)
    structure_count: int = eqx.field(static=True)
    modal_count: int = eqx.field(static=True)
    grounded_counts: tuple | None = eqx.field(static=True)
    free_count: int = eqx.field(static=True)
    blocks: tuple = eqx.field(static=True)

    def __init__(self, rotors, bodies, bearings, meshes, motor, motor_body, load_body=None,
                 alpha=0.0, beta=0.0, name="coupled gear train", modal_cutoff_hz=DEFAULT_CUTOFF_HZ,
                 counts=None, driveline_stiffness=None):
        self.rotors = tuple(rotors)
        self.bodies = tuple(bodies)
        self.bearings = tuple(bearings)
        self.meshes = tuple(meshes)
        self.motor = motor
        self.motor_body = motor_body
        self.load_body = load_body
        self.alpha = alpha
        self.beta = beta
        self.driveline_stiffness = driveline_stiffness
        self.name = name
        self.modal_cutoff_hz = float(modal_cutoff_hz)
        _check_names(self)
        self.ratios = _speed_ratios(self)
        if not self.modal_cutoff_hz > 0:
            raise ParameterError(f"modal_cutoff_hz = {modal_cutoff_hz!r}: need a positive frequency (Hz)")
        if driveline_stiffness is not None:
            if load_body is None:
                raise ParameterError("load.driveline_stiffness: the driveline needs a [load] body to act on")
        counts = _mode_counts(self) if counts is None else tuple(counts)
        self.rigid_count, self.structure_count, self.modal_count, self.free_count = counts[:4]
        self.grounded_counts = (counts[4:] or None) if len(counts) > 4 else _grounded_counts(self, counts)
        self.blocks = structure_blocks(self)

    def __check_init__(self):
        check_nonnegative("damping.alpha", self.alpha, "1/s")
        check_nonnegative("damping.beta", self.beta, "s")
        if self.driveline_stiffness is not None:        # here, so that validate() checks edits too
            check_positive("load.driveline_stiffness", self.driveline_stiffness, "N m/rad")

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
            ring = 1 if g1.internal else 2 if g2.internal else 0
            a, d1, d2 = line_of_action(r1.position, r2.position, mesh.pressure_angle, mesh.helix_angle,
                                       mesh.hand, sense, ring)
            v1, v2 = mesh_row(a, d1, d2, g1.base_radius, g2.base_radius)
            row = jnp.zeros(self.n_dof)
            o1, o2 = self.node_offset(g1.rotor, g1.node), self.node_offset(g2.rotor, g2.node)
            row = row.at[o1:o1 + N_DOF].add(v1).at[o2:o2 + N_DOF].add(v2)
            rows.append(row)
        return jnp.stack(rows) if rows else jnp.zeros((0, self.n_dof))

    # ---- what the analyses of the torsional form read (jaxgear.model.linear_form) ----
    @property
    def kbar(self):
        """Mean mesh stiffnesses kbar_j (N/m)."""
        return jnp.stack([jnp.asarray(m.kbar, float) for m in self.meshes]) if self.meshes else jnp.zeros(0)

    @property
    def half_backlash(self):
        """b_j (m), one per mesh."""
        return jnp.stack([jnp.asarray(m.half_backlash, float) for m in self.meshes])

    @property
    def dbar(self):
        """Mean loaded static deflections dbar_j (m)."""
        return jnp.stack([jnp.asarray(m.excitation.dbar, float) for m in self.meshes])

    @property
    def mesh_names(self) -> tuple:
        return tuple(m.name for m in self.meshes)

    @property
    def mesh_orders(self) -> tuple:
        """Mesh frequency per motor revolution, one per mesh: Z_driver |ratio| (floats)."""
        return tuple(float(Fraction(self.body(m.gears[0]).teeth) * abs(self._ratio(self.body(m.gears[0]).rotor)))
                     for m in self.meshes)

    def _ratio(self, rotor) -> Fraction:
        return Fraction(self.speed_ratio(rotor)).limit_denominator(10 ** 6)

    @property
    def exact_mesh_orders(self) -> tuple:
        """Each mesh's tooth order per motor revolution as an exact fraction (``Z_driver
        |ratio|``), as a torsional train's (:attr:`jaxgear.model.graph.GearTrain.exact_mesh_orders`)."""
        return tuple(Fraction(self.body(m.gears[0]).teeth) * abs(self._ratio(self.body(m.gears[0]).rotor))
                     for m in self.meshes)

    def fundamental_order(self, ze=None) -> Fraction:
        """w_f / w_motor = GCD of every mesh order and Ze over the rationals (docs/model.md 8)."""
        ze = float(np.asarray(self.motor.ze if ze is None else ze))
        return rational_gcd(list(self.exact_mesh_orders) + [Fraction(ze).limit_denominator(1000)])

    def has_ground_shaft(self) -> bool:
        """True when the train has a driveline to the vehicle (:attr:`driveline_stiffness`),
        the general model's load path."""
        return self.driveline_stiffness is not None

    @property
    def load_shaft(self) -> str | None:
        """``"driveline"``, the row of the driveline twist xi in the general model's
        histories (as the torsional train's load shaft), or None without a driveline."""
        return "driveline" if self.has_ground_shaft() else None

    def mean_mesh_forces(self, torque=None, grounded=None):
        """Static transverse mesh forces Fbar_j (N) at the mean motor torque."""
        return static_mesh_forces(self, self.motor.torque if torque is None else torque)

    def excitation_loads(self):
        """Mesh force (N) at which each mesh's series hold (``MeshExcitation.load``)."""
        need = any(m.excitation.load is None for m in self.meshes)
        drive = self.mean_mesh_forces() if need else None
        return jnp.stack([drive[j] if m.excitation.load is None else jnp.asarray(m.excitation.load, float)
                          for j, m in enumerate(self.meshes)])

    def coordinate_names(self, grounded: bool = False) -> tuple:
        """Names of the reported rows of the coupled form (:mod:`jaxgear.model.coupled.form`):
        the meshes' deflections (m), in the general model the driveline twist
        ``"driveline"`` (rad), then the bearings' forces in x, y, z (N)."""
        return (self.mesh_names + (("driveline",) if grounded else ())
                + tuple(f"bearing.{b.name}.{d}" for b in self.bearings for d in ("x", "y", "z")))

    def bearing_rows(self, grounded: bool = False) -> slice:
        """Where the bearing force rows sit among :meth:`coordinate_names`."""
        start = len(self.meshes) + (1 if grounded else 0)
        return slice(start, start + 3 * len(self.bearings))

    def shaft_stiffness(self, grounded: bool = False):
        """The rows after the meshes that act: none in the drive-mode models (the structure
        acts mode by mode: :mod:`jaxgear.model.coupled.form`), the driveline spring
        (N m/rad) in the general model."""
        if not grounded:
            return jnp.zeros(0)
        if self.driveline_stiffness is None:
            raise ParameterError(f"{self.name}: the general model (3dof) needs a driveline to the vehicle;"
                                 " give [load] a body and its driveline_stiffness (N m/rad), or use the drive-mode"
                                 " model (nti, ntv)")
        return jnp.reshape(jnp.asarray(self.driveline_stiffness, float), (1,))

    def shaft_damping(self, grounded: bool = False):
        return self.beta * self.shaft_stiffness(grounded)

    def matrices(self, grounded: bool = False):
        """(M, K, C, G) of the linear model about the static equilibrium (module docstring);
        G per rad/s of the motor shaft. ``grounded``: the general model's, with the
        driveline spring :attr:`driveline_stiffness` on the load body (:meth:`driveline_row`)."""
        ms, ks, gs = self.shaft_matrices()
        mb, gb = self.body_matrices()
        kb, cb = self.bearing_matrices()
        v = self.mesh_rows()
        km = v.T @ (self.kbar[:, None] * v)
        m = ms + mb
        k = ks + kb + km
        if grounded:
            r = self.driveline_row()
            k = k + self.shaft_stiffness(True)[0] * jnp.outer(r, r)
        return m, k, self.alpha * m + self.beta * k + cb, gs + gb

    def driveline_row(self):
        """The driveline twist xi (rad) as a row over the DOFs, shape (n_dof,): the load
        body's rotation in its direction of motion (the vehicle end follows its nominal
        motion, docs/model.md 2)."""
        if self.load_body is None:
            raise ParameterError(f"{self.name}: the driveline needs a [load] body")
        lb = self.body(self.load_body)
        sense = 1.0 if self.speed_ratio(lb.rotor) > 0 else -1.0
        return jnp.zeros(self.n_dof).at[self.node_offset(lb.rotor, lb.node) + 5].set(sense)

    def modal_form(self, grounded: bool):
        """The :class:`jaxgear.model.linear_form.LinearForm` the integrator runs: modal
        coordinates of the structure without its meshes (:func:`jaxgear.model.coupled.form.coupled_form`)."""
        return coupled_form(self, grounded)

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
        if g1.internal and g2.internal:
            raise ParameterError(f"mesh.{m.name}: both gears ({g1.name!r}, {g2.name!r}) are rings"
                                 " (internal = true); a ring meshes with an external gear inside it")
        ring, pinion = (g1, g2) if g1.internal else (g2, g1)
        if ring.internal and ring.teeth <= pinion.teeth:
            raise ParameterError(f"mesh.{m.name}: the ring {ring.name!r} has {ring.teeth} teeth, the gear"
                                 f" inside it {pinion.name!r} {pinion.teeth}; a ring needs more teeth than its pinion")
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
                    value = (1 if a.internal or b.internal else -1) * ratio[r] * Fraction(a.teeth, b.teeth)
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


def _grounded_counts(t: CoupledTrain, counts):
    """(rigid, kept) of the general model: the driveline holds the free rotation."""
    if t.driveline_stiffness is None:
        return None
    if any(_traced(x) for x in jax.tree_util.tree_leaves((t.rotors, t.bodies, t.bearings, t.meshes,
                                                           t.driveline_stiffness))):
        return (0, 0)
    m, k, _, _ = (np.asarray(a) for a in t.matrices(grounded=True))
    rigid = int(np.sum(_frequencies(m, k) < 1.0))
    return rigid, max(counts[1] - rigid, 1)


def _mode_counts(t: CoupledTrain):
    """(rigid, structure, kept, free): the rigid-body motions of the whole train (below 1 Hz),
    the structure's modes without the meshes below ``modal_cutoff_hz``, their difference
    (at least one), and the structure's free motions (below 1 Hz), when the train's numbers
    are concrete; zeros otherwise (a train being traced keeps the counts it was built with,
    via ``counts``)."""
    if any(_traced(x) for x in jax.tree_util.tree_leaves((t.rotors, t.bodies, t.bearings, t.meshes))):
        return 0, 0, 0, 0
    m, k, _, _ = (np.asarray(a) for a in t.matrices())
    v = np.asarray(t.mesh_rows())
    ks = k - v.T @ (np.asarray(t.kbar)[:, None] * v)
    rigid = int(np.sum(_frequencies(m, k) < 1.0))
    fs = _frequencies(m, ks)
    structure = int(np.sum(fs < t.modal_cutoff_hz))
    return rigid, structure, max(structure - rigid, 1), int(np.sum(fs < 1.0))


def torsional_only(system, what: str):
    """Raise a :class:`ParameterError` naming ``what`` when ``system`` is a coupled train:
    the analyses that do not run on the coupled model yet refuse it at their entrance
    rather than returning a wrong answer (docs/coupled.md, Status)."""
    if isinstance(system, CoupledTrain):
        raise ParameterError(f"{what} does not run on a coupled train ({system.name}) yet: the coupled"
                             " model runs coupled_modes, coupled_campbell, coupled_static,"
                             " coupled_linear_response, sweep_continuation, simulate, shooting,"
                             " harmonic_balance and run_transient (docs/coupled.md)")
