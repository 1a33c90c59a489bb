"""Backlash force laws: one interface, exact and smoothed implementations (Eq. 4).

A force law gives the dead-zone function ``g(x)`` (the spring deflection, m) and the
contact indicator ``h(x)`` (1 in contact, 0 in the backlash) of a relative
displacement ``x`` (m) for a half backlash ``b`` (m).
"""

from __future__ import annotations

import abc

import equinox as eqx
import jax
import jax.numpy as jnp
from jax.custom_derivatives import SymbolicZero

from .._errors import check_positive


class AbstractBacklash(eqx.Module):
    """Interface of a backlash force law."""

    @abc.abstractmethod
    def gap(self, x, b):
        """Dead-zone deflection g(x) (m), Eq. (4b)."""

    @abc.abstractmethod
    def contact(self, x, b):
        """Contact indicator h(x) in [0, 1], Eq. (4c)."""

    @abc.abstractmethod
    def slopes(self, x, b):
        """(g, h, dg/dx, dh/dx, dg/db, dh/db) at x (m) for the half backlash b (m): the
        law and its first derivatives, for the derivative rule of :func:`mesh_force`."""


class ExactBacklash(AbstractBacklash):
    """The piecewise-linear dead zone of Eq. (4).

    ``g = x - b`` (x > b), ``0`` (|x| <= b), ``x + b`` (x < -b); ``h = 1`` outside the
    backlash, ``0`` inside. g is continuous (its slope jumps at |x| = b); h jumps.
    """

    def gap(self, x, b):
        return x - jnp.clip(x, -b, b)

    def contact(self, x, b):
        return (jnp.abs(x) > b).astype(x.dtype)

    def slopes(self, x, b):
        h = self.contact(x, b)
        zero = jnp.zeros_like(h)
        return self.gap(x, b), h, h, zero, -self.side(x, b), zero

    def side(self, x, b):
        """Which branch x is on: +1 drive flank (x > b), -1 coast flank (x < -b), 0 in the backlash."""
        return jnp.where(x > b, 1.0, jnp.where(x < -b, -1.0, 0.0)).astype(x.dtype)

    def gap_on(self, x, b, side):
        """g(x) on a given branch ``side`` (held fixed, e.g. over a step that ends at a switch)."""
        return jnp.where(side > 0, x - b, jnp.where(side < 0, x + b, 0.0 * x))

    def contact_on(self, side):
        """h on a given branch: 1 on either flank, 0 in the backlash."""
        return jnp.abs(side)


class SmoothBacklash(AbstractBacklash):
    """Softplus-smoothed dead zone of width ``width`` (m).

    ``g = w softplus((x - b)/w) - w softplus(-(x + b)/w)`` and
    ``h = sigmoid((x - b)/w) + sigmoid(-(x + b)/w)``. Both tend to the exact law as
    ``w -> 0``; the largest difference in g is ``w ln 2`` at ``|x| = b``, and in
    contact at a deflection d beyond the boundary the error is ``w exp(-d/w)``.
    The default 0.25 um is 1/40 of the paper's smallest static deflection (10.4 um
    at 200 Nm) and 1/500 of the smallest half backlash.
    """

    width: float = 0.25e-6

    def __check_init__(self):
        check_positive("width", self.width, "m")

    def gap(self, x, b):
        return _smooth_law(x, b, self.width)[0]

    def contact(self, x, b):
        return _smooth_law(x, b, self.width)[1]

    def slopes(self, x, b):
        w = self.width
        a, c = (x - b) / w, -(x + b) / w
        s1, s2 = jax.nn.sigmoid(a), jax.nn.sigmoid(c)
        d1, d2 = s1 * (1 - s1), s2 * (1 - s2)
        g, h = _smooth_law(x, b, w)
        return g, h, s1 + s2, (d1 - d2) / w, s2 - s1, -(d1 + d2) / w


@jax.custom_jvp
def _smooth_law(x, b, w):
    """(g, h) of :class:`SmoothBacklash` with one derivative rule written in the two
    sigmoids, so that reverse mode keeps two coefficients per mesh and stage instead of
    the intermediates of softplus and sigmoid."""
    a, c = (x - b) / w, -(x + b) / w
    return w * (jax.nn.softplus(a) - jax.nn.softplus(c)), jax.nn.sigmoid(a) + jax.nn.sigmoid(c)


@_smooth_law.defjvp
def _smooth_law_jvp(primals, tangents):
    x, b, w = primals
    dx, db, dw = tangents
    a, c = (x - b) / w, -(x + b) / w
    s1, s2 = jax.nn.sigmoid(a), jax.nn.sigmoid(c)
    sp1, sp2 = jax.nn.softplus(a), jax.nn.softplus(c)
    g, h = w * (sp1 - sp2), s1 + s2
    d1, d2 = s1 * (1 - s1), s2 * (1 - s2)
    dg = (s1 + s2) * dx + (s2 - s1) * db + (sp1 - sp2 - a * s1 + c * s2) * dw
    dh = ((d1 - d2) * dx - (d1 + d2) * db - (a * d1 + c * d2) * dw) / w
    return (g, h), (dg, dh)


def mesh_force(law: AbstractBacklash, x, rate, k, c, b, damping_in_backlash: bool = False):
    """The mesh force of Eq. (4), ``F = k g(x) + c h(x) rate`` (N), with ``h = 1`` where the
    damper also acts in the backlash.

    Args:
        law: the backlash law.
        x: relative deflection q - e (m).
        rate: its rate q' - e' (m/s).
        k: mesh stiffness (N/m); c: mesh damping (N s/m); b: half backlash (m).

    Written with one derivative rule in the law's :meth:`AbstractBacklash.slopes`,
    ``dF = (k g_x + c h_x r) dx + c h dr + g dk + h r dc + (k g_b + c h_b r) db``, so that
    reverse mode keeps two coefficients per mesh and stage (of dx and dr) instead of the
    law's intermediates (measured on the band objective's gradient: its forward pass
    0.37 -> 0.25 s, against 0.20 s for the objective alone); terms whose tangent is zero
    are dropped.
    """
    return _mesh_force(bool(damping_in_backlash), law, x, rate, k, c, b)


def _force_formula(damp_all, law, x, r, k, c, b):
    h = 1.0 if damp_all else law.contact(x, b)
    return k * law.gap(x, b) + c * h * r


_mesh_force = jax.custom_jvp(_force_formula, nondiff_argnums=(0,))


def _is_zero(t):
    return all(isinstance(leaf, SymbolicZero)
               for leaf in jax.tree_util.tree_leaves(t, is_leaf=lambda z: isinstance(z, SymbolicZero)))


def _mesh_force_jvp(damp_all, primals, tangents):
    law, x, r, k, c, b = primals
    dlaw, dx, dr, dk, dc, db = tangents
    g, h, g_x, h_x, g_b, h_b = law.slopes(x, b)
    if damp_all:
        h, h_x, h_b = jnp.ones_like(h), jnp.zeros_like(h), jnp.zeros_like(h)
    force = k * g + c * h * r
    terms = []
    if not _is_zero(dx):
        terms.append((k * g_x + c * h_x * r) * dx)
    if not _is_zero(dr):
        terms.append((c * h) * dr)
    if not _is_zero(dk):
        terms.append(g * dk)
    if not _is_zero(dc):
        terms.append((h * r) * dc)
    if not _is_zero(db):
        terms.append((k * g_b + c * h_b * r) * db)
    if not _is_zero(dlaw):                      # the law's own parameters (the width)
        dlaw = jax.tree_util.tree_map(
            lambda p, t: jnp.zeros_like(p) if isinstance(t, SymbolicZero) else t, law, dlaw,
            is_leaf=lambda z: isinstance(z, SymbolicZero))
        terms.append(jax.jvp(lambda l: _force_formula(damp_all, l, x, r, k, c, b), (law,), (dlaw,))[1])
    tangent = sum(terms[1:], terms[0]) if terms else jnp.zeros_like(force)
    return force, jnp.broadcast_to(tangent, jnp.shape(force))


_mesh_force.defjvp(_mesh_force_jvp, symbolic_zeros=True)
