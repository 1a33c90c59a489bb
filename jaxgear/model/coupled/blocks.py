"""The blocks a coupled train's structure falls apart into without its meshes, and the
natural frequencies of a block (NumPy, at build time: the counts are static fields of
:class:`jaxgear.model.coupled.train.CoupledTrain`). SI units."""

from __future__ import annotations

import jax
import numpy as np

from ..._errors import _traced


def frequencies(m, kk):
    """Natural frequencies (Hz) of (M, K), by shift-invert about 1 Hz (numpy)."""
    sigma = (2 * np.pi) ** 2
    chol = np.linalg.cholesky(m)
    x = np.linalg.solve(kk + sigma * m, chol)
    mu = np.linalg.eigvalsh((chol.T @ x + (chol.T @ x).T) / 2)
    return np.sqrt(np.clip(1.0 / mu - sigma, 0.0, None)) / (2 * np.pi)


def structure_blocks(t) -> tuple:
    """The structure without its meshes falls apart into blocks of DOFs that nothing
    couples (each shaft on its bearings; on a straight shaft with bearings that do not
    couple the planes, its bending in x-z and in y-z, its axial motion and its torsion):
    ``((dofs, kept, zeros), ...)``, each block's DOF indices ascending, its modes below
    ``modal_cutoff_hz`` and below 1 Hz, ordered by their first DOF. The modal basis
    (:func:`jaxgear.model.coupled.form.modal_basis`) takes each block's modes on their own,
    so that a design parameter moving two blocks' modes past each other does not swap
    their places. Empty where the numbers are traced (the basis then takes the whole
    structure at once)."""
    if any(_traced(x) for x in jax.tree_util.tree_leaves((t.rotors, t.bodies, t.bearings, t.meshes))):
        return ()
    m, k, _, _ = (np.asarray(a) for a in t.matrices())
    v = np.asarray(t.mesh_rows())
    ks = k - v.T @ (np.asarray(t.kbar)[:, None] * v)
    link = (np.abs(m) + np.abs(ks)) > 0
    n = m.shape[0]
    label = -np.ones(n, int)
    for start in range(n):                              # connected components of the pattern
        if label[start] >= 0:
            continue
        label[start], todo = start, [start]
        while todo:
            i = todo.pop()
            for j in np.flatnonzero(link[i] & (label < 0)):
                label[j] = start
                todo.append(j)
    out = []
    for root in sorted(set(label.tolist())):
        dofs = np.flatnonzero(label == root)
        fs = frequencies(m[np.ix_(dofs, dofs)], ks[np.ix_(dofs, dofs)])
        out.append((tuple(int(d) for d in dofs), int(np.sum(fs < t.modal_cutoff_hz)), int(np.sum(fs < 1.0))))
    return tuple(out)
