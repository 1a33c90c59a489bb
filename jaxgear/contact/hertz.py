"""Contact laws of one slice: the force-approach law of a tooth pair's local contact.

:class:`SliceContact` holds the per-slice data (tooth compliance and contact geometry);
:class:`WeberHertz` is Weber's (1949) line contact with Hertzian flattening (stiffens
with load, the default) and :class:`LinearHertz` Yang & Lin's (1987) load-independent
contact stiffness, both behind :class:`AbstractHertz`.
"""

from __future__ import annotations

import abc

import equinox as eqx
import jax
import jax.numpy as jnp


class SliceContact(eqx.Module):
    """Per-slice data of the contact law: linear compliance and contact geometry (SI)."""

    compliance: jnp.ndarray   # tooth pair compliance per unit face width (m^2/N), transverse
    radius: jnp.ndarray       # relative normal radius of curvature R (m)
    depth1: jnp.ndarray       # Weber's h_1 (m)
    depth2: jnp.ndarray       # Weber's h_2 (m)
    cos_bb: jnp.ndarray       # cos(beta_b)
    young: jnp.ndarray
    poisson: jnp.ndarray


class AbstractHertz(eqx.Module):
    """Interface: force-approach law of one slice (tooth compliance in series with contact)."""

    @abc.abstractmethod
    def deflection(self, f, sc: SliceContact):
        """Approach u (m) along the transverse line of action at load f (N/m of face width)."""

    @abc.abstractmethod
    def force(self, u, sc: SliceContact):
        """Load f (N/m of face width) at approach u >= 0 (m); 0 where u <= 0."""

    @abc.abstractmethod
    def slope(self, u, sc: SliceContact):
        """df/du (N/m^2) at approach u (m), 0 where u <= 0; written in closed form in f, so
        that its own derivative is exact (the iterative inversion in ``force`` gives exact
        first derivatives only)."""


class LinearHertz(AbstractHertz):
    """Load-independent contact stiffness of Yang & Lin (1987): ``k_h = pi E L / (4 (1 - nu^2))``."""

    def _c(self, sc):
        return sc.compliance + 4 * (1 - sc.poisson ** 2) / (jnp.pi * sc.young) / sc.cos_bb

    def deflection(self, f, sc):
        return f * self._c(sc)

    def force(self, u, sc):
        return jnp.clip(u, 0.0, None) / self._c(sc)

    def slope(self, u, sc):
        return jnp.where(u > 0, 1.0 / self._c(sc), 0.0)


class WeberHertz(AbstractHertz):
    """Weber's (1949) line-contact approach with Hertzian flattening (stiffens with load).

    Normal approach at normal line load w: ``C w [ln(h1 h2 / (C R w)) - nu/(1-nu)]``,
    ``C = 2 (1 - nu^2) / (pi E)``. For a transverse slice force f per unit face width
    the normal line load is ``w = f`` (the contact line is ``1/cos(beta_b)`` longer
    and the normal force ``1/cos(beta_b)`` larger) and the transverse approach is the
    normal one over ``cos(beta_b)``.

    Attributes:
        iterations: Newton iterations of the inversion u -> f (static).
    """

    iterations: int = eqx.field(static=True, default=12)

    def _terms(self, sc):
        cc = 2 * (1 - sc.poisson ** 2) / (jnp.pi * sc.young)
        lam = jnp.log(sc.depth1 * sc.depth2 / (cc * sc.radius)) - sc.poisson / (1 - sc.poisson)
        return sc.compliance, cc / sc.cos_bb, lam

    def deflection(self, f, sc):
        a, b, lam = self._terms(sc)
        return f * (a + b * (lam - jnp.log(f)))

    def force(self, u, sc):
        a, b, lam = self._terms(sc)
        pos = u > 0
        lu = jnp.log(jnp.where(pos, u, 1.0))

        def resid(x, a, b, lam, lu):             # ln u(e^x) - ln u = 0, concave increasing in x
            return x + jnp.log(a + b * (lam - x)) - lu

        def step(x, a, b, lam, lu):
            d = a + b * (lam - x)
            return x - resid(x, a, b, lam, lu) / (1 - b / d)

        sg = jax.lax.stop_gradient
        a0, b0, l0, lu0 = sg(a), sg(b), sg(lam), sg(lu)
        # load with the linear compliance only; with none (the Hertzian part alone, as the
        # coupled face model uses it) the start is the top of Weber's range, f = e^(lam - 1)
        x = jnp.where(a0 > 0, lu0 - jnp.log(jnp.where(a0 > 0, a0, 1.0)), l0 - 1.0)
        x = jnp.minimum(x, l0)                   # Weber's law holds for f < e^lam only
        x = lu0 - jnp.log(a0 + b0 * (l0 - x))    # >= root, and the tangent step lands left
        x = jax.lax.fori_loop(0, self.iterations, lambda i, x: step(x, a0, b0, l0, lu0), x)
        x = step(sg(x), a, b, lam, lu)           # implicit-function derivative
        return jnp.where(pos, jnp.exp(x), 0.0)

    def slope(self, u, sc):
        a, b, lam = self._terms(sc)
        f = self.force(u, sc)
        lf = jnp.log(jnp.where(u > 0, f, 1.0))
        return jnp.where(u > 0, 1.0 / (a + b * (lam - lf - 1.0)), 0.0)   # 1 / (du/df)



__all__ = ["SliceContact", "AbstractHertz", "LinearHertz", "WeberHertz"]
