"""Calibration of the contact model to a reference mean mesh stiffness.

:func:`calibrate_stiffness_scale` finds the :attr:`GearPair.stiffness_scale` at which
the mean stiffness matches one from FE, a rig or another program (never on by default),
:func:`calibrated_pair` applies it, and :func:`reference_kbar_from_csv` reads such a
reference from a TE/stiffness CSV file.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, check_positive
from .geometry import GearPair
from .modifications import Modifications
from .solve import solve_contact
from .te_import import read_excitation_csv


def calibrate_stiffness_scale(pair: GearPair, mods: Modifications, force, kbar_n_per_m, *,
                              rtol: float = 1e-6, max_iterations: int = 12, **solver) -> float:
    """The :attr:`GearPair.stiffness_scale` at which the mean mesh stiffness is ``kbar_n_per_m``.

    For a reference mean stiffness from FE, a test rig or another program (never on by
    default: the model's own answer is its prediction). Every slice's stiffness is
    scaled, so a linear slice law scales kbar exactly; with Weber's contact the
    fixed-point iteration ``s <- s kbar_ref / kbar(s)`` converges in a few steps.

    Args:
        pair, mods, force: as :func:`solve_contact` (the design and load to match at).
        kbar_n_per_m: the reference mean stiffness (N/m), > 0.
        rtol: relative tolerance on kbar.
        max_iterations: at most this many contact solves.
        solver: options of :func:`solve_contact` (the same as the model uses later).

    Returns:
        The scale (a float, > 0). The scaled pair is ``eqx.tree_at(lambda p:
        p.stiffness_scale, pair, scale)`` or :func:`calibrated_pair`.

    Raises:
        ParameterError: a non-positive target, or no convergence (naming both kbar).
    """
    check_positive("kbar_n_per_m", kbar_n_per_m, "N/m")
    target = float(kbar_n_per_m)
    scale = float(np.asarray(pair.stiffness_scale))
    kbar = float("nan")
    for _ in range(int(max_iterations)):
        trial = eqx.tree_at(lambda p: p.stiffness_scale, pair, jnp.asarray(scale, float))
        kbar = float(np.mean(np.asarray(solve_contact(trial, mods, force, **solver).stiffness)))
        if abs(kbar / target - 1) < rtol:
            return scale
        scale *= target / kbar
    raise ParameterError(f"calibration to kbar = {target / 1e6:.6g} N/um did not converge: kbar ="
                         f" {kbar / 1e6:.6g} N/um after {max_iterations} solves")


def calibrated_pair(pair: GearPair, mods: Modifications, force, kbar_n_per_m, **solver) -> GearPair:
    """``pair`` with the :func:`calibrate_stiffness_scale` that gives mean stiffness ``kbar_n_per_m``."""
    scale = calibrate_stiffness_scale(pair, mods, force, kbar_n_per_m, **solver)
    return eqx.tree_at(lambda p: p.stiffness_scale, pair, jnp.asarray(scale, float))


def reference_kbar_from_csv(path, *, teeth: int | None = None, force_n=None) -> float:
    """Mean mesh stiffness (N/m) of a TE/stiffness curve in the CSV import's layout.

    The table's own stiffness column when it has one, else Eq. (9) ``Fbar / q_s`` at
    ``force_n`` (:func:`jaxgear.read_excitation_csv`).
    """
    ex = read_excitation_csv(path, teeth=teeth, force_n=force_n, harmonics=1)
    return float(np.asarray(ex.kbar))



__all__ = ["calibrate_stiffness_scale", "calibrated_pair", "reference_kbar_from_csv"]
