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

from .._errors import check_positive


class AbstractBacklash(eqx.Module):
    """Interface of a backlash force law."""

    @abc.abstractmethod
    def gap(self, x, b):
        """Dead-zone deflection g(x) (m), Eq. (4b)."""

    @abc.abstractmethod
    def contact(self, x, b):
        """Contact indicator h(x) in [0, 1], Eq. (4c)."""


class ExactBacklash(AbstractBacklash):
    """The piecewise-linear dead zone of Eq. (4).

    ``g = x - b`` (x > b), ``0`` (|x| <= b), ``x + b`` (x < -b); ``h = 1`` outside the
    backlash, ``0`` inside. g is continuous (its slope jumps at |x| = b); h jumps.
    """

    def gap(self, x, b):
        return x - jnp.clip(x, -b, b)

    def contact(self, x, b):
        return (jnp.abs(x) > b).astype(x.dtype)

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
        w = self.width
        return w * (jax.nn.softplus((x - b) / w) - jax.nn.softplus(-(x + b) / w))

    def contact(self, x, b):
        w = self.width
        return jax.nn.sigmoid((x - b) / w) + jax.nn.sigmoid(-(x + b) / w)
