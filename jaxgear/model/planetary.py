"""Planetary gear stages as bodies and planet meshes of a :class:`GearTrain`.

:func:`planetary_stage` builds the planets and the sun-planet and ring-planet meshes of
one purely rotational planetary stage after Lin & Parker (1999): every member turns
about the stage axis only (no translations, no bearing compliance); the planets ride on
the carrier, whose rotation enters every planet mesh through the carrier radius and
the pressure angle.

References:

* J. Lin and R. G. Parker, "Analytical characterization of the unique properties of
  planetary gear free vibration", ASME J. Vibration and Acoustics 121 (1999) 316-321
  (the purely rotational model and its planet modes of multiplicity N - 1).
* R. G. Parker and J. Lin, "Mesh phasing relationships in planetary and epicyclic
  gears", ASME J. Mechanical Design 126 (2004) 365-370 (the mesh phases below and the
  rule that mesh harmonic l excites the rotational modes only when l Zs / N is an
  integer, for equally spaced planets).

Sign conventions (those of :mod:`jaxgear.model.parts`): all members of the stage
(sun s, ring r, carrier c, planets p) turn positive in one absolute sense, and with base
radii ``r_s, r_r, r_p`` and carrier radius ``r_c`` (the radius of the planet centres)

    sun-planet n (external):  q_sn = r_s phi_s + r_p phi_pn - r_c cos(alpha) phi_c
    ring-planet n (internal): q_rn = r_r phi_r - r_p phi_pn - r_c cos(alpha) phi_c

with ``r_c cos(alpha) = r_s + r_p = r_r - r_p``. A member held rigidly is named ``"ground"``
or ``"housing"`` (the same here); a member held elastically (a ring on a torsional support) is
a body of its own with a shaft to ``"housing"`` (:class:`jaxgear.model.parts.Shaft`).
"""

from __future__ import annotations

import math
from fractions import Fraction

import jax.numpy as jnp
import numpy as np

from .._errors import ParameterError, _concrete
from .mesh_excitation import MeshExcitation
from .parts import HELD, Body, Mesh

#: Addendum of the planets in modules (standard full-depth teeth), for the overlap check.
ADDENDUM_MODULES = 1.0


def _frac(x: float) -> float:
    """x - floor(x) in [0, 1), with rounding noise next to an integer snapped to 0."""
    f = x - math.floor(x)
    if abs(f) < 1e-12 or abs(f - 1.0) < 1e-12:
        return 0.0
    return f


def _int(where: str, what: str, value) -> int:
    if isinstance(value, (bool, np.bool_)) or not float(value).is_integer():
        raise ParameterError(f"{where}: {what} = {value!r} must be a whole number")
    return int(value)


def planetary_stage(name, *, sun, ring, carrier, planets, teeth_sun, teeth_planet, teeth_ring,
                    module_m, pressure_angle_rad, planet_inertia, planet_mass=0.0,
                    half_backlash, sun_mesh: MeshExcitation, ring_mesh: MeshExcitation,
                    position_angles_rad=None, ring_phase=0.0, sun_tooth=None,
                    ring_tooth=None):
    """The planets and planet meshes of one purely rotational planetary stage.

    Lin & Parker (1999) rotational model; the sun, ring and carrier are bodies the caller
    defines (any of them may be ``"ground"`` or ``"housing"``: a member held rigidly; a
    member on a torsional support is a body with a shaft to ``"housing"``, which holds it at
    nominal speed zero and lets it vibrate). The stage adds N planet
    bodies ``f"{name}.p{n}"`` (n = 1..N) and, for each planet, a sun-planet mesh
    ``f"{name}.sp{n}"`` (bodies (sun, planet), external) and a ring-planet mesh
    ``f"{name}.rp{n}"`` (bodies (ring, planet), ``internal=True``), both carried by
    ``carrier``. Geometry from standard involute relations: base radii
    ``r = m Z cos(alpha) / 2``, carrier radius ``r_c = m (Zs + Zp) / 2``, so that
    ``r_c cos(alpha) = r_s + r_p = r_r - r_p``. A planet's mass orbits with the carrier
    and adds ``m r_c^2`` to its inertia (:meth:`GearTrain.inertias`).

    Mesh phasing (Parker & Lin 2004): planet n sits at the position angle psi_n, measured
    from planet 1 (psi_1 = 0 by default) in the sense in which the sun turns relative to
    the carrier (for the opposite sense pass the angles negated). Its meshes lag those
    of planet 1 by

        gamma_sn = frac(Zs psi_n / (2 pi)),     gamma_rn = frac(-Zr psi_n / (2 pi)) + gamma_sr,

    in mesh periods, with gamma_sr = ``ring_phase`` the phase of the ring-planet mesh
    relative to the sun-planet mesh of one planet; they are written into ``Mesh.phase``
    (excitation evaluated at ``w_m t - 2 pi gamma``). With N equally spaced planets,
    mesh harmonic l then drives the rotational modes (sun, ring, carrier turning) only
    when l Zs / N is an integer; otherwise only the planet modes.

    Args:
        name: stage name, the prefix of the planet and mesh names.
        sun, ring, carrier: body names of the members (or ``"ground"`` / ``"housing"``:
            held rigidly).
        planets: number of planets N (>= 1).
        teeth_sun, teeth_planet, teeth_ring: tooth counts Zs, Zp, Zr (Zr = Zs + 2 Zp).
        module_m: transverse module m (m).
        pressure_angle_rad: transverse operating pressure angle alpha (rad), in (0, pi/2).
        planet_inertia: polar inertia of each planet about its own axis (kg m^2).
        planet_mass: mass of each planet (kg), for its orbit about the stage axis.
        half_backlash: (b_sun, b_ring) half backlash of the sun-planet and ring-planet
            meshes along the line of action (m).
        sun_mesh, ring_mesh: excitation of every sun-planet and every ring-planet mesh
            (identical planets), :class:`jaxgear.MeshExcitation`.
        position_angles_rad: planet position angles psi_n (rad), N values; None:
            equally spaced, psi_n = 2 pi (n - 1) / N.
        ring_phase: gamma_sr, the ring-planet mesh phase of each planet relative to its
            sun-planet mesh (mesh periods).
        sun_tooth: tooth table of every sun-planet mesh for the tooth contact model
            (:attr:`Mesh.tooth`: a dict or (key, value) pairs, keys of
            :data:`jaxgear.config.TOOTH_KEYS`, SI; pinion = sun, gear = planet, so the
            pairs are [sun, planet]), or None. Its base radii ``module_m Z
            cos(pressure_angle_rad) / 2`` must be the stage's and its
            ``center_distance_m`` the carrier radius.
        ring_tooth: tooth table of every ring-planet mesh (internal), or None: the same
            keys, pairs in the mesh's body order [ring, planet]; the ring's tip radius is
            its inner (minor) radius, its root radius the outer one and its bore radius
            the outer radius of its rim (:class:`jaxgear.contact.ltca.GearPair` with
            ``internal=True``). Base radii and centre distance checked likewise.

    Returns:
        (bodies, meshes): the N planet :class:`Body` and the 2 N planet :class:`Mesh`
        (sun-planet and ring-planet meshes of planet n together, planet by planet).

    Raises:
        ParameterError: inconsistent tooth counts (Zr != Zs + 2 Zp), N < 1, equally spaced
            planets that cannot be assembled ((Zs + Zr) / N not an integer), planets whose
            tip circles overlap, bad angles, members named twice, or a ``sun_tooth`` or
            ``ring_tooth`` table whose base radii or centre distance differ from the stage's.
    """
    where = f"planetary stage {name!r}"
    n_pl = _int(where, "planets", planets)
    if n_pl < 1:
        raise ParameterError(f"{where}: planets = {n_pl}: need at least one planet (N >= 1)")
    zs = _int(where, "teeth_sun", teeth_sun)
    zp = _int(where, "teeth_planet", teeth_planet)
    zr = _int(where, "teeth_ring", teeth_ring)
    if min(zs, zp, zr) <= 0:
        raise ParameterError(f"{where}: teeth_sun = {zs}, teeth_planet = {zp}, teeth_ring = {zr}:"
                             " need positive tooth counts")
    if zr != zs + 2 * zp:
        raise ParameterError(f"{where}: inconsistent tooth counts: teeth_ring = {zr} must equal"
                             f" teeth_sun + 2 teeth_planet = {zs} + 2 x {zp} = {zs + 2 * zp}"
                             " (coaxial sun, planets and ring)")
    members = {"sun": sun, "ring": ring, "carrier": carrier}
    for role, body in members.items():
        if not isinstance(body, str) or not body:
            raise ParameterError(f"{where}: {role} = {body!r}: give a body name or 'ground' / 'housing'")
    named = [b for b in members.values() if b not in HELD]
    if len(set(named)) != len(named):
        raise ParameterError(f"{where}: sun = {sun!r}, ring = {ring!r}, carrier = {carrier!r}:"
                             " each member needs its own body (or 'ground' / 'housing')")
    if len(named) == 0:
        raise ParameterError(f"{where}: sun, ring and carrier are all held ({sun!r}, {ring!r},"
                             f" {carrier!r}): the stage cannot turn")

    m_c = _concrete(module_m)
    if m_c is not None and not (np.ndim(m_c) == 0 and np.isfinite(m_c) and m_c > 0):
        raise ParameterError(f"{where}: module_m = {m_c} m: must be finite and positive")
    a_c = _concrete(pressure_angle_rad)
    if a_c is not None and not (np.ndim(a_c) == 0 and np.isfinite(a_c) and 0.0 < a_c < np.pi / 2):
        raise ParameterError(f"{where}: pressure_angle_rad = {a_c} rad: must lie in (0, pi/2)")
    i_c = _concrete(planet_inertia)
    if i_c is not None and not (np.all(np.isfinite(i_c)) and np.all(i_c > 0)):
        raise ParameterError(f"{where}: planet_inertia = {i_c} kg m^2: must be finite and positive")
    mass_c = _concrete(planet_mass)
    if mass_c is not None and not (np.all(np.isfinite(mass_c)) and np.all(mass_c >= 0)):
        raise ParameterError(f"{where}: planet_mass = {mass_c} kg: must be finite and non-negative")
    if np.shape(half_backlash) != (2,):
        raise ParameterError(f"{where}: half_backlash = {half_backlash!r}: give (b_sun, b_ring) in m")
    b_sun, b_ring = half_backlash[0], half_backlash[1]
    for what, ex in (("sun_mesh", sun_mesh), ("ring_mesh", ring_mesh)):
        if not isinstance(ex, MeshExcitation):
            raise ParameterError(f"{where}: {what} must be a jaxgear.MeshExcitation,"
                                 f" got {type(ex).__name__}")

    # ---- planet positions and mesh phases ----------------------------------------------
    if position_angles_rad is None:
        if (zs + zr) % n_pl:
            raise ParameterError(
                f"{where}: {n_pl} equally spaced planets cannot be assembled: (teeth_sun +"
                f" teeth_ring) / planets = ({zs} + {zr}) / {n_pl} = {(zs + zr) / n_pl:.6g} is not an"
                " integer (give position_angles_rad for unequal spacing, or change N or the teeth)")
        psi = [2 * math.pi * n / n_pl for n in range(n_pl)]
        # exact phases: Zs psi_n / 2 pi = Zs n / N
        gam_s = [float(Fraction(zs * n, n_pl) % 1) for n in range(n_pl)]
        gam_r = [float(Fraction(-zr * n, n_pl) % 1) for n in range(n_pl)]
    else:
        psi = [float(x) for x in np.asarray(position_angles_rad, dtype=float).reshape(-1)]
        if len(psi) != n_pl:
            raise ParameterError(f"{where}: position_angles_rad has {len(psi)} values for"
                                 f" {n_pl} planets")
        if not all(math.isfinite(x) for x in psi):
            raise ParameterError(f"{where}: position_angles_rad = {psi}: must be finite")
        gam_s = [_frac(zs * x / (2 * math.pi)) for x in psi]
        gam_r = [_frac(-zr * x / (2 * math.pi)) for x in psi]

    # ---- planets must not overlap: neighbouring centres further apart than a tip diameter
    if n_pl > 1 and m_c is not None:
        wrapped = sorted(x % (2 * math.pi) for x in psi)
        gaps = [b - a for a, b in zip(wrapped, wrapped[1:])] + [wrapped[0] + 2 * math.pi - wrapped[-1]]
        gap = min(gaps)
        rc_v = float(m_c) * (zs + zp) / 2.0
        centre = 2.0 * rc_v * math.sin(gap / 2.0)
        tip = float(m_c) * (zp + 2.0 * ADDENDUM_MODULES)
        if centre <= tip:
            raise ParameterError(
                f"{where}: the planets would overlap: neighbouring planet centres"
                f" {centre * 1e3:.6g} mm apart (angle {math.degrees(gap):.6g} deg at carrier radius"
                f" {rc_v * 1e3:.6g} mm) but the planet tip diameter is {tip * 1e3:.6g} mm"
                f" (N = {n_pl}, Zp = {zp})")

    if sun_tooth is not None:
        _check_stage_tooth(name, "sun_tooth", sun_tooth, (zs, zp), ("sun", "planet"), m_c, a_c, zs + zp)
    if ring_tooth is not None:
        _check_stage_tooth(name, "ring_tooth", ring_tooth, (zr, zp), ("ring", "planet"), m_c, a_c, zs + zp)

    # ---- geometry (differentiable in module and pressure angle) ---------------------------
    cos_a = jnp.cos(pressure_angle_rad)
    r_s = module_m * zs * cos_a / 2.0
    r_p = module_m * zp * cos_a / 2.0
    r_r = module_m * zr * cos_a / 2.0
    r_c = module_m * (zs + zp) / 2.0

    bodies, meshes = [], []
    for n in range(n_pl):
        planet = f"{name}.p{n + 1}"
        bodies.append(Body(planet, planet_inertia, planet_mass))
        meshes.append(Mesh(f"{name}.sp{n + 1}", (sun, planet), (zs, zp), jnp.stack([r_s, r_p]),
                           b_sun, sun_mesh, carrier=carrier, carrier_radius=r_c,
                           pressure_angle=pressure_angle_rad, internal=False, phase=gam_s[n],
                           tooth=sun_tooth))
        meshes.append(Mesh(f"{name}.rp{n + 1}", (ring, planet), (zr, zp), jnp.stack([r_r, r_p]),
                           b_ring, ring_mesh, carrier=carrier, carrier_radius=r_c,
                           pressure_angle=pressure_angle_rad, internal=True,
                           phase=gam_r[n] + ring_phase, tooth=ring_tooth))
    return tuple(bodies), tuple(meshes)


def _check_stage_tooth(name, key, tooth, teeth, members, m_c, a_c, zc) -> None:
    """A stage's sun-planet or ring-planet tooth table against the stage: base radii and
    centre distance (the carrier radius ``m (Zs + Zp) / 2``, ``zc = Zs + Zp``)."""
    p = f"planetary.{name}.{key}"
    try:
        table = dict(tooth.items() if isinstance(tooth, dict) else tooth)
    except (TypeError, ValueError):
        raise ParameterError(f"{p} = {tooth!r}: give a table (dict or (key, value) pairs)") from None
    m, a, cd = (table.get(k) for k in ("module_m", "pressure_angle_rad", "center_distance_m"))
    if m_c is None or a_c is None or not all(isinstance(v, (int, float)) for v in (m, a)):
        return
    want = float(m_c) * np.array(teeth, dtype=float) * math.cos(float(a_c)) / 2
    got = float(m) * np.array(teeth, dtype=float) * math.cos(float(a)) / 2
    if np.any(np.abs(got - want) > 1e-4 * want):
        raise ParameterError(
            f"{p}: base radii module_m Z cos(pressure_angle_rad) / 2 = [{got[0]:.7g}, {got[1]:.7g}] m"
            f" (module_m = {float(m):.7g} m, pressure_angle_rad = {float(a):.7g} rad, teeth"
            f" [{members[0]}, {members[1]}] = [{teeth[0]}, {teeth[1]}]) do not match the stage's"
            f" {members[0]} and {members[1]} base radii [{want[0]:.7g}, {want[1]:.7g}] m"
            " (need 1e-4 relative)")
    if isinstance(cd, (int, float)):
        rc = float(m_c) * zc / 2
        if abs(float(cd) - rc) > 1e-4 * rc:
            raise ParameterError(
                f"{p}.center_distance_m = {float(cd):.7g} m: must equal the carrier radius"
                f" module_m (Zs + Zp) / 2 = {rc:.7g} m (the planet centres)")


__all__ = ["planetary_stage", "ADDENDUM_MODULES"]
