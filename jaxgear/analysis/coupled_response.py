"""The linear steady response of a coupled train over speed: mesh deflections and the
dynamic force at every bearing (docs/coupled.md, section 5).

With every mesh on the drive flank at its mean stiffness the coupled model is linear and
time-invariant (:meth:`CoupledTrain.matrices`). Its excitations are the torsional model's
(:mod:`jaxgear.analysis.linear`): the motor ripple at ``k Ze w1`` on the motor body's
rotation, and each mesh's loaded static deflection and unloaded TE at ``k w_mj``. A mesh
force ``F_j = kbar_j (v_j . u - o_j) + c_j (v_j . u' - o_j')`` acts back as ``-v_j F_j``, so
the offsets ``o_j`` force the train by ``v_j (kbar_j + i w c_j) o_j``. One complex solve
per harmonic,

    (K - w^2 M + i w (C + Omega G)) U = F,     Omega = w1 (the motor shaft's spin),

gives the node amplitudes; a bearing's force on the housing is ``(K_b + i w C_b) U_node``
and a mesh deflection ``v_j . U - eps_j`` (m). Every function here is JAX throughout:
gradients flow to every leaf (bearing stiffnesses, diameters, stations, inertias).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._errors import check_speed
from ..model.coupled.train import N_DOF, CoupledTrain
from ..model.excitation import rpm_to_rad_s

#: The bearing force directions reported (of the node's six): x, y, z (N).
FORCE_DIRECTIONS = ("x", "y", "z")


class CoupledResponse(eqx.Module):
    """The linear response at the speeds ``rpm``, harmonic by harmonic.

    Attributes:
        rpm: motor speeds (rpm), shape (S,).
        orders: each harmonic's order per motor revolution, shape (H,).
        sources: what drives each harmonic: "ripple" or the mesh's name (static).
        mesh: mesh deflection amplitudes (m), shape (S, H, meshes).
        bearing: bearing force amplitudes on the housing over (x, y, z, tx, ty, phi)
            (N, N m), shape (S, H, bearings, 6).
        meshes, bearings: names (static).
    """

    rpm: jnp.ndarray
    orders: jnp.ndarray
    mesh: jnp.ndarray
    bearing: jnp.ndarray
    sources: tuple = eqx.field(static=True)
    meshes: tuple = eqx.field(static=True)
    bearings: tuple = eqx.field(static=True)

    def _power(self, amp):
        """Mean square about the mean over harmonics, those at one order added as complex
        first; amp (S, H, ...) -> (S, ...)."""
        o = np.asarray(self.orders)
        same = np.isclose(o[:, None], o[None, :], rtol=1e-12, atol=0.0)
        first = np.argmax(same, axis=1) == np.arange(o.size)
        group = jnp.asarray(same[first].astype(float))            # (G, H)
        summed = jnp.einsum("gh,sh...->sg...", group.astype(amp.dtype), amp)
        return jnp.sum(jnp.real(summed * jnp.conj(summed)), axis=1) / 2.0

    def _rms(self, amp):
        """The square root of :meth:`_power`, with a zero gradient where it is 0 (a
        direction no bearing stiffness loads) instead of NaN."""
        p = self._power(amp)
        safe = jnp.where(p > 0, p, 1.0)
        return jnp.where(p > 0, jnp.sqrt(safe), 0.0)

    def mesh_rms(self):
        """Mesh deflection rms about the mean (m), shape (S, meshes)."""
        return self._rms(self.mesh)

    def bearing_force_rms(self):
        """Bearing force rms in x, y, z (N), shape (S, bearings, 3)."""
        return self._rms(self.bearing[..., :3])

    def bearing_force_power(self):
        """Bearing force mean square in x, y, z (N^2), shape (S, bearings, 3): the smooth
        objective for gradients."""
        return self._power(self.bearing[..., :3])

    def to_dict(self) -> dict:
        """JSON form: ``bearing_force_rms_n`` as {bearing: [[x per speed], [y ...], [z ...]]},
        ``mesh_rms_um`` per mesh, and each bearing's amplitude per order (N) for the map."""
        b = np.asarray(self.bearing_force_rms())
        q = np.asarray(self.mesh_rms())
        amp = np.abs(np.asarray(self.bearing[..., :3]))
        return {"method": "linear", "model": "coupled", "rpm": np.asarray(self.rpm).tolist(),
                "meshes": list(self.meshes), "mesh_rms_um": (q.T * 1e6).tolist(),
                "bearings": list(self.bearings), "directions": list(FORCE_DIRECTIONS),
                "bearing_force_rms_n": {n: b[:, i, :].T.tolist() for i, n in enumerate(self.bearings)},
                "orders": np.asarray(self.orders).tolist(), "order_sources": list(self.sources),
                "bearing_force_amplitude_n": {n: amp[:, :, i, :].transpose(2, 1, 0).tolist()
                                              for i, n in enumerate(self.bearings)}}


def _harmonics(train: CoupledTrain):
    """(source, mesh index or -1, kind, index, order per motor revolution) per harmonic."""
    out = []
    ze = train.motor.ze
    for i in range(train.motor.ripple.shape[0]):
        out.append(("ripple", -1, "ripple", i, (i + 1) * ze))
    for j, m in enumerate(train.meshes):
        g1 = train.body(m.gears[0])
        base = g1.teeth * abs(train.speed_ratio(g1.rotor))
        ex = m.excitation
        for i in range(ex.delta.shape[0]):
            out.append((m.name, j, "delta", i, (i + 1) * base))
        for i in range(ex.upsilon.shape[0]):
            out.append((m.name, j, "upsilon", i, (i + 1) * base))
    return out


def _forcing(train, table, rows):
    """(F (H, n_dof) complex per unit, o_hat (H, meshes), eps_hat (H, meshes), is_mesh (H,)):
    the harmonic right-hand sides before the frequency-dependent mesh factor."""
    n = train.n_dof
    mb = train.body(train.motor_body)
    e_m = jnp.zeros(n).at[train.node_offset(mb.rotor, mb.node) + 5].set(train.speed_ratio(mb.rotor))
    tbar = train.motor.torque
    f_motor, o_hat, eps_hat = [], [], []
    n_mesh = len(train.meshes)
    for src, j, kind, i, _ in table:
        if kind == "ripple":
            amp = -1j * tbar * train.motor.effective_ripple[i] * jnp.exp(1j * train.motor.ripple_phase[i])
            f_motor.append(e_m * amp)
            o_hat.append(jnp.zeros(n_mesh, complex))
            eps_hat.append(jnp.zeros(n_mesh, complex))
            continue
        ex = train.meshes[j].excitation
        a, p = (ex.delta, ex.psi) if kind == "delta" else (ex.upsilon, ex.theta)
        o = jnp.zeros(n_mesh, complex).at[j].set(a[i] * jnp.exp(1j * p[i]))
        f_motor.append(jnp.zeros(n, complex))
        o_hat.append(o)
        eps_hat.append(o if kind == "upsilon" else jnp.zeros(n_mesh, complex))
    return jnp.stack(f_motor), jnp.stack(o_hat), jnp.stack(eps_hat)


def coupled_linear_response(train: CoupledTrain, rpm) -> CoupledResponse:
    """The linear response of ``train`` at the motor speeds ``rpm`` (module docstring).

    Args:
        train: a :class:`CoupledTrain`.
        rpm: motor speeds (rpm), a number or 1-D array, each > 0.

    Returns:
        :class:`CoupledResponse`.
    """
    rpm_np = np.atleast_1d(np.asarray(rpm, float)) if not isinstance(rpm, jax.core.Tracer) else None
    if rpm_np is not None:
        check_speed("rpm", rpm_np)
    rpm = jnp.atleast_1d(jnp.asarray(rpm, float))
    table = _harmonics(train)
    m, k, c, g = train.matrices()
    rows = train.mesh_rows()
    kbar = train.kbar
    cm = train.beta * kbar
    f0, o_hat, eps_hat = _forcing(train, table, rows)
    orders = jnp.stack([jnp.asarray(t[4], float) for t in table])
    boff = np.array([train.node_offset(b.rotor, b.node) for b in train.bearings])
    kb = jnp.stack([b.stiffness for b in train.bearings])
    cb = jnp.stack([b.damping for b in train.bearings])

    def at_speed(r):
        w1 = rpm_to_rad_s(r)

        def one(order, f, o, eps):
            w = order * w1
            rhs = f + rows.T @ ((kbar + 1j * w * cm) * o)
            dyn = k - w ** 2 * m + 1j * w * (c + w1 * g)
            u = jnp.linalg.solve(dyn, rhs)
            q = rows @ u - eps
            nodes = u[boff[:, None] + np.arange(N_DOF)[None, :]]            # (B, 6)
            fb = jnp.einsum("bij,bj->bi", kb + 1j * w * cb, nodes)
            return q, fb

        return jax.vmap(one)(orders, f0, o_hat, eps_hat)

    q, fb = jax.lax.map(at_speed, rpm)
    return CoupledResponse(rpm=rpm, orders=orders, mesh=q, bearing=fb,
                           sources=tuple(t[0] for t in table), meshes=tuple(mm.name for mm in train.meshes),
                           bearings=tuple(b.name for b in train.bearings))
