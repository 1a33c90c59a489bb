"""Tooth micro-geometry of one mesh: :class:`Modifications` and the initial separation it gives.

Profile crown, lead crown and tip relief, as the pair's combined separation along the
transverse line of action (:func:`modification_separation`, the ``g(s, z)`` of the load
sharing), and Table 3's modifications of trains A, B and C.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp

from .._errors import ParameterError, check_nonnegative, check_positive
from ..model.presets import TABLE3
from .geometry import GearPair

UM = 1e-6


class Modifications(eqx.Module):
    """Tooth micro-geometry of one mesh, as separations along the transverse line of action.

    Amounts are the pair's combined modification (pinion plus gear) and are all
    leaves, so gradients can be taken with respect to them.

    ``g(s, z) = lambda ((s - s_m) / (L / 2))^2 + eta (2 z / b)^2 + relief(s)`` with
    ``s_m`` the middle and ``L = s_E - s_A`` the length of the path of contact, and
    ``relief = C_a (x / L_a)^p`` over the last ``L_a`` of roll at each tip
    (``x`` the distance into the relief zone; ``p = 1`` linear, ``p = 2`` parabolic).

    Attributes:
        profile_crown_m: profile crown lambda (m), the separation at both ends of the
            active path (paper Table 3).
        lead_crown_m: lead crown eta (m), the separation at both face ends (Table 3).
        tip_relief_m: tip relief C_a (m) at the tip of each gear (both ends of the path).
        tip_relief_length_m: roll length L_a of each relief zone (m); ``None``: the
            zone of single-pair contact in the transverse section, ``(eps_alpha - 1) p_bt``.
        tip_relief_shape: "linear" or "parabolic" (static).
    """

    profile_crown_m: float = 0.0
    lead_crown_m: float = 0.0
    tip_relief_m: float = 0.0
    tip_relief_length_m: float | None = None
    tip_relief_shape: str = eqx.field(static=True, default="linear")

    def __check_init__(self):
        check_nonnegative("profile_crown_m", self.profile_crown_m, "m")
        check_nonnegative("lead_crown_m", self.lead_crown_m, "m")
        check_nonnegative("tip_relief_m", self.tip_relief_m, "m")
        if self.tip_relief_length_m is not None:
            check_positive("tip_relief_length_m", self.tip_relief_length_m, "m")
        if self.tip_relief_shape not in ("linear", "parabolic"):
            raise ParameterError(f"tip_relief_shape = {self.tip_relief_shape!r}: choose 'linear' or"
                                 " 'parabolic'")


def table3_modifications(train: str) -> tuple[Modifications, Modifications]:
    """(mesh 1, mesh 2) modifications of gear train ``train`` ("A", "B", "C") in Table 3."""
    key = str(train).upper()
    if key not in TABLE3:
        raise ParameterError(f"train = {train!r}: Table 3 has {', '.join(sorted(TABLE3))}")
    d = TABLE3[key]
    return tuple(Modifications(profile_crown_m=d["profile_crown_um"][j] * UM,
                               lead_crown_m=d["lead_crown_um"][j] * UM) for j in range(2))


def modification_separation(pair: GearPair, mods: Modifications, s, z):
    """Initial (unloaded) separation g(s, z) (m) of the flanks at roll length s, axial z (m).

    The separation that the micro-geometry ``mods`` opens between the flanks of
    ``pair`` before any load (importable from :mod:`jaxgear.contact.ltca` as
    ``separation`` too; not :func:`jaxgear.leaves_drive_flank`, formerly ``jaxgear.separation``, a sensitivity function)."""
    s_a, s_e = pair.path
    half = (s_e - s_a) / 2
    g = mods.profile_crown_m * ((s - (s_a + half)) / half) ** 2
    g = g + mods.lead_crown_m * (2 * z / pair.face_width_m) ** 2
    la = mods.tip_relief_length_m
    if la is None:
        la = (pair.transverse_contact_ratio - 1.0) * pair.base_pitch
    p = 1 if mods.tip_relief_shape == "linear" else 2
    x_tip1 = jnp.clip((s - (s_e - la)) / la, 0.0, None)     # pinion tip (end of path)
    x_tip2 = jnp.clip(((s_a + la) - s) / la, 0.0, None)     # gear tip (start of path)
    return g + mods.tip_relief_m * (x_tip1 ** p + x_tip2 ** p)



__all__ = ["Modifications", "table3_modifications", "modification_separation", "UM"]
