"""Natural modes of a coupled lateral-torsional-axial train (docs/coupled.md, section 5).

At rest the undamped modes solve ``K phi = w^2 M phi`` (:meth:`CoupledTrain.matrices`,
every mesh in drive-flank contact at its mean stiffness). At a motor speed ``Omega`` the
gyroscopic matrix splits each bending pair into a forward and a backward whirl:
``(-w^2 M + i w Omega G + K) phi = 0``, solved as the first-order problem of size
2 n_dof (undamped, as ROSS's ``wn``). Each mode is labelled by where its kinetic energy
lies, ``e_k = Re(conj(phi_k) (M phi)_k)`` summed over the DOFs of each kind
(torsional phi, lateral x and y, axial z, tilt tx and ty), and at speed by its whirl: the
sense in which the nodes' (x, y) orbits and tilts turn, against each shaft's spin.

Rigid-body motions (zero frequency: the free rotation of the drive-mode model, an axial
motion that no bearing holds) are counted, not listed: modes below ``min_hz`` (1 Hz).
"""

from __future__ import annotations

import equinox as eqx
import numpy as np

from .._errors import ParameterError, check_speed
from ..model.coupled.beam import NODE_DOFS
from ..model.coupled.train import DOF_KIND, CoupledTrain

KINDS = ("torsional", "lateral", "axial", "tilt")


class CoupledModes(eqx.Module):
    """Modes of a :class:`CoupledTrain`.

    Attributes:
        frequencies_hz: natural frequencies above ``min_hz`` (Hz), ascending, shape (n,).
        shares: kinetic-energy share of each kind (:data:`KINDS`) per mode, shape (n, 4),
            rows summing to 1.
        kinds: the largest share's kind per mode (static).
        whirl: per mode "forward", "backward" or "" (at rest, a planar orbit, or under 5 %
            of the kinetic energy in bending) (static).
        shapes: mode shapes as columns over the DOFs (complex at speed), shape (n_dof, n).
        damping_ratios: modal damping ratios at rest (``phi^T C phi / (2 w phi^T M phi)``).
        rpm: the motor shaft's speed (rpm). rigid: number of modes below ``min_hz``.
        dofs: (shaft, node, dof) of each row of ``shapes`` (static).
    """

    frequencies_hz: np.ndarray
    shares: np.ndarray
    shapes: np.ndarray
    damping_ratios: np.ndarray
    kinds: tuple = eqx.field(static=True)
    whirl: tuple = eqx.field(static=True)
    rpm: float = eqx.field(static=True)
    rigid: int = eqx.field(static=True)
    dofs: tuple = eqx.field(static=True)

    def n_dof_text(self) -> str:
        """'N DOFs on S shafts' for a report line."""
        shafts = len({d[0] for d in self.dofs})
        return f"{len(self.dofs)} DOFs on {shafts} shaft{'s' if shafts != 1 else ''}"

    def to_dict(self) -> dict:
        """Plain-Python form for JSON: frequencies_hz, kinds, whirl, energy_shares (per
        mode, by kind), damping_ratios, rpm, rigid_modes, and the kinds' names."""
        return {
            "model": "coupled",
            "rpm": float(self.rpm),
            "frequencies_hz": np.asarray(self.frequencies_hz).tolist(),
            "kinds": list(self.kinds),
            "whirl": list(self.whirl),
            "energy_shares": np.round(np.asarray(self.shares), 6).tolist(),
            "share_kinds": list(KINDS),
            "damping_ratios": np.asarray(self.damping_ratios).tolist(),
            "rigid_modes": int(self.rigid),
        }


def _shares(m, phi):
    """Kinetic-energy share by kind of each column of ``phi``, shape (n, 4)."""
    e = np.real(np.conj(phi) * (m @ phi))                       # (n_dof, n)
    kinds = np.array([KINDS.index(DOF_KIND[d]) for d in NODE_DOFS] * (m.shape[0] // len(NODE_DOFS)))
    out = np.stack([e[kinds == i].sum(axis=0) for i in range(len(KINDS))], axis=1)
    out = np.clip(out, 0.0, None)
    return out / np.maximum(out.sum(axis=1, keepdims=True), 1e-300)


def _whirl(train: CoupledTrain, phi) -> tuple:
    """Forward/backward whirl of each complex mode: the orbit sense of (x, y) and of the
    tilt (ty, -tx) at every node, weighted by amplitude, against the shaft's spin sign."""
    out = []
    signs = np.concatenate([np.full(r.n_nodes, np.sign(train.speed_ratio(r.name))) for r in train.rotors])
    u = phi.reshape(-1, len(NODE_DOFS), phi.shape[1])
    x, y, tx, ty = u[:, 0], u[:, 1], u[:, 3], u[:, 4]
    for j in range(phi.shape[1]):
        # with u(t) = Re(U e^{i w t}), an (X, Y) orbit turns counter-clockwise when
        # Im(conj(X) Y) < 0; the tilt's tip (the spin axis) is at (ty, -tx)
        sense = -(signs * 2 * np.imag(np.conj(x[:, j]) * y[:, j])).sum()
        sense -= (signs * 2 * np.imag(np.conj(ty[:, j]) * -tx[:, j])).sum()
        amp = (np.abs(x[:, j]) ** 2 + np.abs(y[:, j]) ** 2 + np.abs(tx[:, j]) ** 2 + np.abs(ty[:, j]) ** 2).sum()
        w = sense / amp if amp > 0 else 0.0
        out.append("forward" if w > 0.05 else "backward" if w < -0.05 else "")
    return tuple(out)


def _shift(min_hz):
    """The shift sigma = (2 pi min_hz)^2 (1/s^2) of the shift-invert solves."""
    return (2 * np.pi * max(min_hz, 1e-3)) ** 2


def _undamped(m, k, sigma):
    """(w, phi): the undamped modes of ``K phi = w^2 M phi``, mass-normalised, ascending.

    Solved shift-inverted, ``L^T (K + sigma M)^-1 L y = y / (w^2 + sigma)`` with ``M = L L^T``,
    so that the low modes keep their relative accuracy when the model also holds very stiff
    or very light parts (a near-rigid shaft has w^2 of 1e20 beside a bearing mode's 1e7:
    the plain ``L^-1 K L^-T`` loses the low one in rounding)."""
    chol = np.linalg.cholesky(m)
    x = np.linalg.solve(k + sigma * m, chol)
    mu, y = np.linalg.eigh((chol.T @ x + (chol.T @ x).T) / 2)
    mu, y = mu[::-1], y[:, ::-1]
    w2 = 1.0 / mu - sigma
    phi = np.linalg.solve(chol.T, y)
    return np.sqrt(np.clip(w2, 0.0, None)), phi


def coupled_modes(train: CoupledTrain, rpm: float = 0.0, min_hz: float = 1.0, matrices=None) -> CoupledModes:
    """The natural modes of ``train`` at motor speed ``rpm`` (module docstring).

    Args:
        train: a :class:`CoupledTrain`.
        rpm: the motor shaft's speed (rpm); 0 (default) for the modes at rest, else the
            gyroscopic split (each shaft at its own ratio).
        min_hz: modes below this frequency (Hz) are rigid-body motions: counted, not listed.
        matrices: ``train.matrices()`` if the caller has them (a speed grid reuses them).

    Returns:
        :class:`CoupledModes`, frequencies ascending.
    """
    if not isinstance(train, CoupledTrain):
        raise ParameterError(f"coupled_modes needs a CoupledTrain, got {type(train).__name__}")
    check_speed("rpm", rpm) if rpm else None
    m, k, c, g = (np.asarray(a) for a in (train.matrices() if matrices is None else matrices))
    n = m.shape[0]
    sigma = _shift(min_hz)
    if rpm == 0:
        w, phi = _undamped(m, k, sigma)
        keep = w / (2 * np.pi) >= min_hz
        phi = phi[:, keep]
        w = w[keep]
        mm = np.einsum("ij,ik,kj->j", phi, m, phi)
        zeta = np.einsum("ij,ik,kj->j", phi, c, phi) / (2 * w * mm)
        whirl = ("",) * w.size
        shapes = phi
    else:
        omega = rpm * 2 * np.pi / 60.0
        # B z' = A z with z = (u, u'); shift-invert about s > 0: (A - s B)^-1 B has 1 / (lam - s)
        eye, zero = np.eye(n), np.zeros((n, n))
        a = np.block([[zero, eye], [-k, -omega * g]])
        b = np.block([[eye, zero], [zero, m]])
        s = np.sqrt(sigma)
        nu, vec = np.linalg.eig(np.linalg.solve(a - s * b, b))
        lam = s + 1.0 / nu
        order = np.argsort(np.abs(lam.imag))
        lam, vec = lam[order], vec[:, order]
        pos = lam.imag > 2 * np.pi * min_hz
        lam, vec = lam[pos], vec[:n, pos]
        w = lam.imag
        shapes = vec / np.linalg.norm(vec, axis=0)
        zeta = np.full(w.size, np.nan)
    rigid = n - w.size
    shares = _shares(m, shapes)
    if rpm != 0:
        bending = shares[:, KINDS.index("lateral")] + shares[:, KINDS.index("tilt")]
        whirl = tuple(s if b > 0.05 else "" for s, b in zip(_whirl(train, shapes), bending))
    kinds = tuple(KINDS[i] for i in np.argmax(shares, axis=1))
    return CoupledModes(frequencies_hz=w / (2 * np.pi), shares=shares, shapes=shapes,
                        damping_ratios=np.asarray(zeta), kinds=kinds, whirl=whirl, rpm=float(rpm),
                        rigid=int(rigid), dofs=tuple(train.dof_labels()))
