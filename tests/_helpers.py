"""Helpers shared by the tests (not fixtures)."""

import equinox as eqx
import jax.numpy as jnp


def quiet(system, ripple=False):
    """``system`` with no mesh excitation (constant stiffness and deflection, no TE);
    the motor ripple is removed too unless ``ripple``."""
    s = system
    for j in range(2):
        m = s.meshes[j]
        for f in ("kappa", "delta", "upsilon"):
            s = eqx.tree_at(lambda s, j=j, f=f: getattr(s.meshes[j], f), s, jnp.zeros_like(getattr(m, f)))
    if not ripple:
        s = eqx.tree_at(lambda s: s.motor.ripple, s, jnp.zeros_like(s.motor.ripple))
    return s
