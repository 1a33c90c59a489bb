"""Quasi-static loaded tooth contact analysis (LTCA) of a helical gear pair.

The paper takes ``k_j(t)``, ``q_sj(t)`` and ``eps_j(t)`` (its Eqs. 3b-3d and 9) from a
quasi-static load distribution program run upfront. This module computes them, so
that a gradient can run from the tooth micro-geometry (profile crown, lead crown,
tip relief) and the torque through the dynamics to the response.

The model, in the transverse plane of action (docs/model.md 4 for the outputs):

* **Contact lines.** In the plane of action (roll length ``s`` along the transverse
  line of action, measured from the pinion's base-circle tangent point, by axial
  position ``z``) the contact lines of successive tooth pairs are straight lines
  ``s = s_A + (rho + n) p_bt + z tan(beta_b)`` clipped to the zone
  ``s_A <= s <= s_E``, ``|z| <= b/2``; ``rho`` in [0, 1) is the mesh-cycle fraction
  (``w_m t = 2 pi rho``). Each line is sliced across the face: Gauss-Legendre nodes
  along its clipped length, each node carrying a strip of face width ``dz``. The
  total contact stiffness therefore varies continuously with ``rho``.
* **Slice stiffness: potential energy.** Each slice is a thin spur gear with the
  transverse profile (the "slice method"). The tooth compliance per unit face width
  at contact radius ``r`` is the potential-energy model of Yang & Lin (1987) as
  extended by Tian (2004): beam bending, shear (factor 1.2) and axial
  compression of the non-uniform involute tooth, a straight flank of constant
  thickness below the base circle, plus the fillet-foundation (gear body) term of
  Sainsot, Velex & Duverger (2004). Plane strain (``E / (1 - nu^2)``) by default,
  since the faces (38-40 mm) are about 13 modules wide.
* **Contact: Hertz with flattening.** The local contact approach of the two flanks
  follows Weber's (1949) line-contact formula,
  ``delta_H = C w [ln(h1 h2 / (C R w)) - nu / (1 - nu)]``, ``C = 2 (1 - nu^2) / (pi E)``,
  with ``w`` the normal line load, ``R`` the relative normal radius of curvature and
  ``h_i`` the distances from the contact point to the tooth centre lines along the
  load. It makes the mesh stiffer as the load grows, which is what Table 2 shows
  (629 N/um at 70 N m, 668 N/um at 200 N m). :class:`LinearHertz` (Yang & Lin's
  constant ``pi E / (4 (1 - nu^2))``) is the load-independent alternative.
* **Initial separations** from the micro-geometry (:class:`Modifications`): parabolic
  profile crown along the active path, parabolic lead crown across the face, and tip
  relief (linear or parabolic) at both tips, all as separations along the transverse
  line of action of the mesh (the pair's combined modification).
* **Load sharing.** The gears are rigid bodies apart from the slices: at each
  ``rho`` one approach ``delta`` (the loaded static TE) brings slice ``p`` to
  ``delta - g_p``, taken up by the tooth deflection and the local contact, with the
  loads non-negative, carried only by the slices that touch (complementarity) and
  adding up to ``Fbar``. How a slice's load deflects its neighbours is the face model
  (:mod:`jaxgear.contact.face`): :class:`CoupledSlices` (default), a shear-coupled
  (Pasternak) foundation along each tooth pair's contact line with Weber's approach
  local to each slice, or :class:`IndependentSlices`, every slice on its own. Newton's
  method runs a fixed number of times with gradients stopped; one last Newton step
  with gradients gives the implicit-function derivative at the converged point, so
  ``jax.grad`` and ``jax.jacfwd`` work with respect to the modifications, the torque,
  the material constants and the calibration scale.

Choices where Table 1 is silent: steel (E = 206 GPa, nu = 0.3) and gear bodies held
at half the root radius (Sainsot's ``h_f = r_f / r_bore = 2``: a solid blank on a
shaft of half the root radius); both are fields of :class:`GearPair`.
``GearPair.stiffness_scale`` (1 by default) calibrates the slice stiffness to a
reference (:func:`calibrate_stiffness_scale`).

* **Internal pairs** (``GearPair(internal=True)``: a pinion in a ring gear, the
  ring-planet meshes of a planetary stage). The same model with the internal
  geometry: the ring's roll length is ``T1T2 + s`` (T1 lies between T2 and the pitch
  point), its flank is concave, so the relative radius of curvature is
  ``rho1 rho2 / (rho2 - rho1)``, and the ring tooth hangs inwards from its root circle
  and thickens towards it (:meth:`PotentialEnergyTooth.compliance`, after Chen &
  Shao 2013).

Limitations: the coupling acts along each contact line, not over the whole tooth
face (the unloaded remainder of a tooth beyond the zone of contact does not carry
load); the teeth of one gear do not interact through the body; a ring gear's rim is
taken as a solid body of the same depth (its bending, which thin rims show, is not
modelled); no misalignment, friction or shaft deflection.

How it compares with the paper (tests/test_contact_face.py; README has the table):
with the defaults, train A's mesh 1 is within 3% of Table 2 in kbar and dbar at 70
and 200 N m; mesh 2 is 18-21% softer than Table 2, and within 7% of ISO 6336-1 (the
paper's 831 N/um is 24% stiffer per unit face width than its mesh 1 at equal line
load, which neither this model nor ISO 6336-1 reproduces). The crowns of trains B
and C lower kbar by 0.7, 4.9% (mesh 1) and 0.1, 1.1% (mesh 2), Table 4: 1.0, 5.4,
0.6, 1.9%; independent slices move it by under 1%, the secant split by 13-34%.

Outputs over the mesh cycle: the loaded static TE ``delta(rho)`` and its split
(``definition``, see :func:`solve_contact`) into the unloaded TE ``eps``, the static
mesh deflection ``q_s = delta - eps`` and the mesh stiffness ``k = Fbar / q_s``
(paper Eq. 9): "tangent" (default) takes ``k = dF/d delta``, the slope of the
contact for small vibrations about the loaded state, ``q_s = Fbar / k`` and
``eps = delta - q_s``; "secant" takes ``eps = min_p g_p`` (the rigid rotation to
first contact). Their Fourier coefficients in docs/model.md's convention form a
:class:`jaxgear.MeshExcitation`; the mean of ``eps`` is dropped (the excitation has
harmonics only), which shifts the backlash zone by a constant.

References:
    Yang, D.C.H., Lin, J.Y. (1987) Hertzian damping, tooth friction and bending
    elasticity in gear impact dynamics. J. Mech. Trans. Autom. Des. 109, 189-196.
    Tian, X. (2004) Dynamic simulation for system response of gearbox including
    localized gear faults. MSc thesis, University of Alberta.
    Sainsot, P., Velex, P., Duverger, O. (2004) Contribution of gear body to tooth
    deflections - a new bidimensional analytical formula. J. Mech. Des. 126, 748-752.
    Weber, C. (1949) The deformation of loaded gears and the effect on their
    load-carrying capacity. Sponsored Research (Germany), Report No. 3.
    ISO 6336-1:2006, Calculation of load capacity of spur and helical gears, Sec. 9
    (single stiffness c' and mesh stiffness c_gamma), used here as a cross-check.
    Chen, Z., Shao, Y. (2013) Mesh stiffness of an internal spur gear pair with ring
    gear rim deformation. Mech. Mach. Theory 69, 1-12.

Where each part lives (this module imports them all back, so that
``from jaxgear.contact.ltca import NAME`` keeps working):

* :mod:`jaxgear.contact.geometry`: :class:`GearPair`, :func:`paper_gear_pair`;
* :mod:`jaxgear.contact.modifications`: :class:`Modifications`,
  :func:`table3_modifications`, :func:`modification_separation` (also here as
  ``separation``, its old name);
* :mod:`jaxgear.contact.compliance`: :class:`PotentialEnergyTooth`;
* :mod:`jaxgear.contact.hertz`: :class:`SliceContact`, :class:`WeberHertz`,
  :class:`LinearHertz`;
* :mod:`jaxgear.contact.face`: :class:`CoupledSlices`, :class:`IndependentSlices`;
* :mod:`jaxgear.contact.solve`: :class:`ContactSolution`, :func:`contact_grid`,
  :func:`solve_contact`;
* :mod:`jaxgear.contact.series`: :func:`fourier_coefficients`,
  :func:`excitation_from_contact`, :func:`ltca_excitation`;
* :mod:`jaxgear.contact.calibration`: :func:`calibrate_stiffness_scale`,
  :func:`calibrated_pair`, :func:`reference_kbar_from_csv`;
* :mod:`jaxgear.contact.trains`: :func:`with_ltca_excitations`, :func:`paper_train_ltca`;
* :mod:`jaxgear.contact.iso6336`: :func:`iso6336_mesh_stiffness`;
* :mod:`jaxgear.contact.load_distribution`: the load of a solution per tooth pair and
  along one tooth's passage.
"""

from __future__ import annotations

# the parts, imported back so that the old import paths keep working
from .calibration import calibrate_stiffness_scale, calibrated_pair, reference_kbar_from_csv
from .compliance import PotentialEnergyTooth
from .face import AbstractFace, CoupledSlices, IndependentSlices
from .geometry import DEFAULT_BORE_FRACTION, DEFAULT_RIM_FRACTION, GearPair, paper_gear_pair
from .hertz import AbstractHertz, LinearHertz, SliceContact, WeberHertz
from .iso6336 import iso6336_mesh_stiffness
from .modifications import UM, Modifications, modification_separation, table3_modifications
from .series import excitation_from_contact, fourier_coefficients, ltca_excitation
from .solve import DEFINITIONS, ContactSolution, contact_grid, slice_contact, solve_contact
from .trains import paper_train_ltca, with_ltca_excitations

#: The old names: ``separation`` (the contact one; :func:`jaxgear.leaves_drive_flank`, formerly ``jaxgear.separation``, is a
#: sensitivity function) and ``_slice_contact``.
separation = modification_separation
_slice_contact = slice_contact

__all__ = [
    "GearPair", "paper_gear_pair", "Modifications", "table3_modifications", "separation",
    "PotentialEnergyTooth", "AbstractHertz", "LinearHertz", "WeberHertz", "SliceContact",
    "ContactSolution", "contact_grid", "solve_contact", "fourier_coefficients",
    "excitation_from_contact", "ltca_excitation", "with_ltca_excitations", "paper_train_ltca",
    "iso6336_mesh_stiffness", "calibrate_stiffness_scale", "calibrated_pair",
    "reference_kbar_from_csv", "CoupledSlices", "IndependentSlices",
    "modification_separation",
]
