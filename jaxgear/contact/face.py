"""How the slices of one tooth pair share the load along the face: independent or coupled.

The slice method cuts each contact line into slices across the face. How a load on one
slice deflects its neighbours is the face model, two siblings behind one interface:

* :class:`IndependentSlices`: a Winkler foundation, every slice deflects under its own
  load only. Exact for a uniformly loaded face; a load concentrated by crowning
  deflects only the slices it sits on.
* :class:`CoupledSlices` (the default): the teeth of one pair form an elastic
  foundation with a shear layer along the face, the two-parameter (Pasternak)
  foundation that Ajmi & Velex (2005) use for wide-faced spur and helical teeth. The
  tooth deflection ``w(z)`` along a contact line obeys

      k(z) w - d/dz ( G(z) dw/dz ) = p(z),      G = k lambda^2,

  with ``k = 1 / c`` the slice stiffness per unit face width (N/m^2; c the tooth-pair
  compliance of the potential-energy model), ``p`` the line load (N/m) and free ends
  (``dw/dz = 0``) where the line leaves the zone of contact. A uniform load gives the
  uncoupled answer ``w = c p`` exactly; a concentrated load ``P`` on a long face spreads
  as ``w = P exp(-|z - z0| / lambda) / (2 k lambda)`` (the foundation's Green's function),
  so a load concentrated by a lead crown is carried by the unloaded face around it.
  The decay length ``lambda`` is the order of the spread of a concentrated load on a
  cantilever plate of the tooth's height (Jaramillo 1950; Wellauer & Seireg 1960):
  the default is the mean whole depth of the two teeth, ``r_a - r_f``, a documented
  choice rather than a fitted value.

  The Hertzian approach (:class:`jaxgear.contact.hertz.WeberHertz` or ``LinearHertz``
  without the tooth compliance) stays local to each slice, in series with ``w``.

Discretisation: the nodes are the slice nodes of :func:`jaxgear.contact.solve.contact_grid`
(Gauss-Legendre along each clipped contact line); the foundation is lumped at the nodes
(``k dz``) and the shear layer is linear finite elements between neighbouring nodes, so
that with ``lambda -> 0`` the coupled model is the independent one exactly.

The load sharing is the minimum of a convex energy (tooth strain energy plus the
Hertzian energy of each slice, less ``F delta``) over the tooth deflections ``w`` and
the approach ``delta``; Newton's method runs a fixed number of times with gradients
stopped, from the independent-slice solution, and one last Newton step with gradients
gives the implicit-function derivative at the converged point.

References:
    Ajmi, M., Velex, P. (2005) A model for simulating the quasi-static and dynamic
    behaviour of solid wide-faced spur and helical gears. Mech. Mach. Theory 40, 173-190.
    Pasternak, P.L. (1954) On a new method of analysis of an elastic foundation by means
    of two foundation constants. Gosudarstvennoe Izdatelstvo, Moscow.
    Jaramillo, T.J. (1950) Deflections and moments due to a concentrated load on a
    cantilever plate of infinite length. J. Appl. Mech. 17, 67-72.
    Wellauer, E.J., Seireg, A. (1960) Bending strength of gear teeth by cantilever-plate
    theory. J. Eng. Ind. 82, 213-222.
"""

from __future__ import annotations

import abc

import equinox as eqx
import jax
import jax.numpy as jnp

from .._errors import check_positive


class AbstractFace(eqx.Module):
    """Interface: how the slices of one contact line share the load along the face."""

    @abc.abstractmethod
    def decay_length(self, pair):
        """Decay length lambda (m) of the coupling along the face (0: independent slices)."""

    @abc.abstractmethod
    def share(self, pair, force, g, z, dz, sc, hertz, iterations: int):
        """Load sharing over the slices at every cycle point.

        Args:
            pair: the :class:`jaxgear.GearPair` (for the decay length).
            force: total transverse mesh force per cycle point (N), shape (N,).
            g, z, dz: initial separation (m), axial position (m) and face width (m) of
                every slice, shape (N, lines, P); ``dz = 0`` off the zone of contact.
            sc: the slices' :class:`jaxgear.contact.hertz.SliceContact`, same shape.
            hertz: the slice contact law (:class:`jaxgear.contact.hertz.AbstractHertz`).
            iterations: Newton iterations (static).

        Returns:
            (delta, load, tangent): the approach (loaded static TE, m) per cycle point,
            the line load of every slice (N/m) and the tangent stiffness dF/d delta
            (N/m) per cycle point. Differentiable by the implicit-function theorem.
        """


class IndependentSlices(AbstractFace):
    """Every slice deflects under its own load only (a Winkler foundation)."""

    def decay_length(self, pair):
        return 0.0

    def share(self, pair, force, g, z, dz, sc, hertz, iterations):
        n = g.shape[0]
        flat = lambda a: a.reshape(n, -1)  # noqa: E731
        scf = jax.tree_util.tree_map(flat, sc)
        delta, tangent = solve_independent(force, flat(g), flat(dz), scf, hertz, iterations)
        u = jnp.where(dz > 0, delta[:, None, None] - g, 0.0)
        return delta, hertz.force(u, sc), tangent


class CoupledSlices(AbstractFace):
    """Slices coupled along the face by a shear layer (a Pasternak foundation).

    Attributes:
        decay_length_m: decay length lambda (m) of a concentrated load along the face;
            None: the mean whole depth ``r_a - r_f`` of the two teeth.
    """

    decay_length_m: float | None = None

    def __check_init__(self):
        if self.decay_length_m is not None:
            check_positive("decay_length_m", self.decay_length_m, "m")

    def decay_length(self, pair):
        if self.decay_length_m is not None:
            return self.decay_length_m
        return jnp.mean(pair.tip_radius_m - pair.root_radius_m)

    def share(self, pair, force, g, z, dz, sc, hertz, iterations):
        n = g.shape[0]
        flat = lambda a: a.reshape(n, -1)  # noqa: E731
        start, _ = solve_independent(force, flat(g), flat(dz), jax.tree_util.tree_map(flat, sc),
                                     hertz, iterations)            # the approach only
        local = eqx.tree_at(lambda c: c.compliance, sc, jnp.zeros_like(sc.compliance))
        delta, _, load, tangent = solve_coupled(force, g, z, dz, sc, local, hertz, iterations,
                                                self.decay_length(pair), start)
        return delta, load, tangent


#: Face models by name (``jaxgear ltca --ltca-face``).
FACES = {"coupled": CoupledSlices, "independent": IndependentSlices}


def face_operator(z, dz, compliance, decay_length):
    """The foundation of each contact line as a symmetric tridiagonal matrix.

    Args:
        z: axial node positions (m), shape (..., P), ascending along each line.
        dz: face width of each node (m), shape (..., P); 0 for lines off the zone.
        compliance: tooth-pair compliance per unit face width (m^2/N), shape (..., P).
        decay_length: lambda (m), scalar.

    Returns:
        (diag, off): the diagonal (..., P) and the magnitude of the off-diagonal (..., P-1)
        of the stiffness matrix K (N/m): ``diag(dz / c)`` plus the shear layer
        ``G = lambda^2 / c`` as linear elements between neighbouring nodes, so that
        ``(K w)_i = diag_i w_i - off_(i-1) w_(i-1) - off_i w_(i+1)``; the identity for
        lines off the zone.
    """
    k = 1.0 / compliance
    on = dz > 0
    diag = jnp.where(on, dz * k, 1.0)
    h = jnp.diff(z, axis=-1)
    both = on[..., 1:] & on[..., :-1]
    ge = decay_length ** 2 * (k[..., 1:] + k[..., :-1]) / 2
    off = jnp.where(both, ge / jnp.where(both, h, 1.0), 0.0)      # element stiffness (N/m)
    pad = [(0, 0)] * (off.ndim - 1)
    diag = diag + jnp.pad(off, pad + [(0, 1)]) + jnp.pad(off, pad + [(1, 0)])
    return diag, off


def face_stiffness(z, dz, compliance, decay_length):
    """:func:`face_operator` as a dense matrix (N/m), shape (..., P, P)."""
    diag, off = face_operator(z, dz, compliance, decay_length)
    p = z.shape[-1]
    upper = jnp.pad(off, [(0, 0)] * (off.ndim - 1) + [(0, 1)])[..., :, None] * jnp.eye(p, k=1)
    return diag[..., None] * jnp.eye(p) - upper - upper.swapaxes(-1, -2)


def _apply(diag, off, w):
    """``K w`` for the tridiagonal K of :func:`face_operator`, w of shape (..., P)."""
    pad = [(0, 0)] * (off.ndim - 1)
    return (diag * w - jnp.pad(off * w[..., :-1], pad + [(1, 0)])
            - jnp.pad(off * w[..., 1:], pad + [(0, 1)]))


def _tridiagonal_solve(diag, off, rhs):
    """Solve ``K x = rhs`` for the symmetric tridiagonal K (diagonally dominant, so the
    Thomas algorithm needs no pivoting); rhs of shape (..., P, m). A scan over the nodes:
    no LAPACK call, cheap under vmap and in reverse mode."""
    d = jnp.moveaxis(diag, -1, 0)
    o = jnp.moveaxis(off, -1, 0)
    r = jnp.moveaxis(rhs, -2, 0)

    def forward(carry, x):
        cp, rp = carry                       # previous c' and d'
        di, oi_prev, ri, oi = x              # diag_i, off_(i-1), rhs_i, off_i
        den = di + oi_prev * cp
        cn = -oi / den
        rn = (ri + oi_prev[..., None] * rp) / den[..., None]
        return (cn, rn), (cn, rn)

    o_prev = jnp.concatenate([jnp.zeros_like(o[:1]), o], axis=0)
    o_next = jnp.concatenate([o, jnp.zeros_like(o[:1])], axis=0)
    init = (jnp.zeros_like(d[0]), jnp.zeros_like(r[0]))
    _, (c, rr) = jax.lax.scan(forward, init, (d, o_prev, r, o_next))

    def backward(x_next, y):
        ci, ri = y
        x = ri - ci[..., None] * x_next
        return x, x

    _, x = jax.lax.scan(backward, jnp.zeros_like(r[0]), (c, rr), reverse=True)
    return jnp.moveaxis(x, 0, -2)


def solve_independent(force, g, dz, sc, hertz, iterations: int):
    """Approach delta (m) with sum dz f(max(delta - g, 0)) = force, per cycle point.

    Arrays g, dz and sc have shape (N, P). The total load is convex and increasing
    in delta, so Newton from an upper bound converges from above.
    """
    active = dz > 0
    sg = jax.lax.stop_gradient

    def total(delta, g, dz, sc):
        u = jnp.where(active, delta[:, None] - g, 0.0)
        return jnp.sum(dz * hertz.force(u, sc), axis=-1)

    def newton(delta, g, dz, sc, force):
        val, der = jax.jvp(lambda d: total(d, g, dz, sc), (delta,), (jnp.ones_like(delta),))
        return delta - (val - force) / der, der

    g0, sc0, f0, dz0 = sg(g), jax.tree_util.tree_map(sg, sc), sg(force), sg(dz)
    width = jnp.sum(dz0, axis=-1)
    u_hi = jnp.max(jnp.where(active, hertz.deflection((f0 / width)[:, None], sc0), 0.0), axis=-1)
    g_hi = jnp.max(jnp.where(active, g0, -jnp.inf), axis=-1)
    delta = g_hi + u_hi                                 # every slice carries >= force/width
    delta = jax.lax.fori_loop(0, iterations, lambda i, d: newton(d, g0, dz0, sc0, f0)[0], delta)
    delta, _ = newton(sg(delta), g, dz, sc, force)      # implicit-function derivative
    # the tangent dF/d delta at that delta, from the law's closed-form slope, so that its
    # own derivative (the tangent definition's d k / d mods) is exact too
    u = jnp.where(active, delta[:, None] - g, 0.0)
    der = jnp.sum(dz * hertz.slope(u, sc), axis=-1)
    return delta, der



def solve_coupled(force, g, z, dz, sc, local, hertz, iterations, decay_length, delta0):
    """Load sharing with the slices of each line coupled (:class:`CoupledSlices`).

    Args:
        force: total transverse force per cycle point (N), shape (N,).
        g, z, dz: initial separation, axial position and face width of each node (m),
            shape (N, lines, P).
        sc: the nodes' :class:`SliceContact` (its compliance is the coupled tooth part).
        local: ``sc`` with zero tooth compliance: the local (Hertzian) law alone.
        hertz: the contact law.
        iterations: Newton iterations (static).
        decay_length: lambda (m).
        delta0: starting approach (m), shape (N,) (the independent-slice solution).

    Returns:
        (delta, w, load, tangent): approach (m), tooth deflections (m), line loads (N/m)
        and the tangent stiffness dF/d delta with the coupling (N/m).

    Newton's method on the stationarity of the convex energy: with ``D = dz f'(u)``,
    ``[[K + D, -D 1], [-1' D, 1' D 1]] [dw, d delta] = -[K w - dz f, sum dz f - F]``,
    eliminated line by line (the lines share only delta).
    """
    sg = jax.lax.stop_gradient
    on = dz > 0

    def parts(w, delta, g, dz, local):
        u = jnp.where(on, delta[:, None, None] - g - w, 0.0)
        return hertz.force(u, local), dz * hertz.slope(u, local)

    def step(state, g, dz, op, local, force):
        w, delta = state
        diag, off = op
        f, d = parts(w, delta, g, dz, local)
        rw = _apply(diag, off, w) - dz * f
        rd = jnp.sum(dz * f, axis=(1, 2)) - force
        xy = _tridiagonal_solve(diag + d, off, jnp.stack([rw, d], axis=-1))
        x, y = xy[..., 0], xy[..., 1]
        dd = (-rd - jnp.sum(d * x, axis=(1, 2))) / jnp.sum(d * (1 - y), axis=(1, 2))
        return (-x + y * dd[:, None, None] + w, delta + dd)

    op = face_operator(z, dz, sc.compliance, decay_length)
    args0 = (sg(g), sg(dz), jax.tree_util.tree_map(sg, op), jax.tree_util.tree_map(sg, local),
             sg(force))
    d0 = sg(delta0)
    f_start = hertz.force(jnp.where(on, d0[:, None, None] - args0[0], 0.0),
                          jax.tree_util.tree_map(sg, sc))
    w0 = jnp.where(on, sg(sc.compliance) * f_start, 0.0)
    state = jax.lax.fori_loop(0, iterations, lambda i, s: step(s, *args0), (w0, d0))
    state = jax.tree_util.tree_map(sg, state)
    w, delta = step(state, g, dz, op, local, force)     # implicit-function derivative
    f, d = parts(w, delta, g, dz, local)
    y = _tridiagonal_solve(op[0] + d, op[1], d[..., None])[..., 0]
    tangent = jnp.sum(d * (1 - y), axis=(1, 2))
    return delta, w, f, tangent


__all__ = ["AbstractFace", "IndependentSlices", "CoupledSlices", "FACES", "face_operator", "face_stiffness",
           "solve_independent", "solve_coupled"]
