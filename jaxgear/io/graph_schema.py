"""The graph file form's schema: every table and key of a gear-train file, its kind,
unit and meaning (``[[body]]``, ``[[mesh]]`` with ``[mesh.tooth]``, ``[[shaft]]``,
``[[planetary]]``, ``[motor]``, ``[load]``, ``[damping]``; SI units).

The reader (:mod:`jaxgear.io.graph_toml`) checks a file against these tables and the
writer (:mod:`jaxgear.io.graph_writer`) comments every key it writes with them.
"""

from __future__ import annotations

#: Mesh excitation keys of a graph [[mesh]] or a [planetary.sun_mesh] / [planetary.ring_mesh]:
#: key -> (kind, unit, comment). kind: num, arr (list of numbers, per harmonic).
EXCITATION_KEYS = {
    "kbar": ("num", "N/m", "mean mesh stiffness"),
    "kappa": ("arr", "N/m", "stiffness harmonics"),
    "phi": ("arr", "rad", "stiffness phases"),
    "dbar": ("num", "m", "mean loaded static deflection"),
    "delta": ("arr", "m", "static deflection harmonics"),
    "psi": ("arr", "rad", "static deflection phases"),
    "upsilon": ("arr", "m", "unloaded TE harmonics"),
    "theta": ("arr", "rad", "unloaded TE phases"),
    "load": ("num", "N", "mesh force at which the series hold (default: static force at motor.torque)"),
}

#: Tooth table of a graph [[mesh]] (``[mesh.tooth]``, right after its [[mesh]] entry): the
#: geometry and material of :class:`jaxgear.contact.ltca.GearPair` (teeth: the mesh's
#: ``teeth``) and the micro-geometry of :class:`jaxgear.contact.ltca.Modifications`, for the
#: tooth contact model (:func:`jaxgear.contact.tooth_tables.mesh_pairs`). key -> (kind,
#: unit, comment); pairs follow the mesh's bodies: (pinion = driver, gear = driven), or
#: (ring, planet) on an internal mesh, where the ring's tip radius is its inner radius,
#: its root radius the outer one and its bore radius the outer radius of its rim.
TOOTH_KEYS = {
    "module_m": ("num", "m", "transverse module m_t"),
    "pressure_angle_rad": ("num", "rad", "transverse pressure angle alpha_t (reference circle)"),
    "helix_angle_rad": ("num", "rad", "helix angle beta (reference circle; 0: spur)"),
    "tip_radius_m": ("pair", "m", "tip radii r_a, pinion and gear"),
    "root_radius_m": ("pair", "m", "root radii r_f, pinion and gear"),
    "tooth_thickness_m": ("pair", "m", "transverse tooth thickness at the reference circle"),
    "face_width_m": ("num", "m", "common face width b"),
    "center_distance_m": ("num", "m", "operating centre distance a"),
    "bore_radius_m": ("pair", "m", "radii at which the gear bodies are held (default r_f / 2; a ring:"
                      " its rim's outer radius, default 1.5 r_f)"),
    "young_pa": ("num", "Pa", "Young's modulus, both gears (default 206e9)"),
    "poisson": ("num", "", "Poisson's ratio, both gears (default 0.3)"),
    "stiffness_scale": ("num", "", "calibration factor on the slice stiffness (default 1)"),
    "profile_crown_m": ("num", "m", "profile crown, pinion + gear"),
    "lead_crown_m": ("num", "m", "lead crown, pinion + gear"),
    "tip_relief_m": ("num", "m", "tip relief at each tip, pinion + gear"),
    "tip_relief_length_m": ("num", "m", "roll length of each relief zone (default: the single-pair zone)"),
    "tip_relief_shape": ("str", "", "'linear' or 'parabolic' (default 'linear')"),
}
#: Keys a tooth table must have (the others take the defaults their comments give).
TOOTH_REQUIRED = ("module_m", "pressure_angle_rad", "helix_angle_rad", "tip_radius_m", "root_radius_m",
                  "tooth_thickness_m", "face_width_m", "center_distance_m", "profile_crown_m",
                  "lead_crown_m", "tip_relief_m")
#: Tooth-table keys that may be 0 (the others must be > 0).
TOOTH_NONNEGATIVE = ("helix_angle_rad", "profile_crown_m", "lead_crown_m", "tip_relief_m")
#: The tip relief shapes taken (``tip_relief_shape``).
TOOTH_SHAPES = ("linear", "parabolic")

#: Graph-form schema: table -> key -> (kind, unit, comment). Kinds: str, num, arr (list of
#: numbers; a single number is a list of one), int, bool, bodies (two names), teeth (two
#: integers), pair (two numbers), table (a sub-table: EXCITATION_KEYS, or TOOTH_KEYS for tooth).
GRAPH_SCHEMA = {
    "body": {
        "name": ("str", "", ""),
        "inertia": ("num", "kg m^2", "polar inertia about the axis"),
        "mass": ("num", "kg", "mass; a planet's orbit adds mass r_c^2 to its carrier (default 0)"),
    },
    "mesh": {
        "name": ("str", "", ""),
        "bodies": ("bodies", "", "driver, driven (planet meshes: sun or ring, planet);"
                   " 'ground' or 'housing' = held"),
        "teeth": ("teeth", "", "Z driver, Z driven"),
        "base_radius_m": ("pair", "m", "base radii, driver and driven"),
        "half_backlash": ("num", "m", "half of the total backlash along the line of action"),
        **EXCITATION_KEYS,
        "phase": ("num", "mesh periods", "mesh phase gamma (default 0)"),
        "carrier": ("str", "", "carrier body of a planet mesh ('ground' or 'housing' = held)"),
        "carrier_radius_m": ("num", "m", "planet-centre radius r_c (planet meshes)"),
        "pressure_angle_rad": ("num", "rad", "operating pressure angle (planet meshes)"),
        "internal": ("bool", "", "true for a ring (internal gear) mesh"),
        "tooth": ("table", "", "tooth geometry and micro-geometry for the contact model"
                  " ([mesh.tooth], TOOTH_KEYS; external meshes only)"),
    },
    "shaft": {
        "name": ("str", "", ""),
        "bodies": ("bodies", "", "the two bodies; the second may be 'ground' (the load end)"
                   " or 'housing' (a support)"),
        "stiffness": ("num", "N m/rad", "torsional stiffness"),
        "damping": ("num", "N m s/rad", "torsional damping (default beta * stiffness)"),
    },
    "planetary": {
        "name": ("str", "", "stage name: planets NAME.pN, meshes NAME.spN and NAME.rpN"),
        "sun": ("str", "", "sun body ('ground' or 'housing' = held)"),
        "ring": ("str", "", "ring body ('ground' or 'housing' = held)"),
        "carrier": ("str", "", "carrier body ('ground' or 'housing' = held)"),
        "planets": ("int", "", "number of planets"),
        "teeth_sun": ("int", "", "Zs"),
        "teeth_planet": ("int", "", "Zp"),
        "teeth_ring": ("int", "", "Zr = Zs + 2 Zp"),
        "module_m": ("num", "m", "transverse module"),
        "pressure_angle_rad": ("num", "rad", "transverse pressure angle"),
        "planet_inertia": ("num", "kg m^2", "inertia of one planet"),
        "planet_mass": ("num", "kg", "mass of one planet (default 0)"),
        "half_backlash": ("pair", "m", "half backlash of the sun-planet, ring-planet meshes"),
        "position_angles_deg": ("arr", "deg", "planet positions (default equally spaced)"),
        "ring_phase": ("num", "mesh periods", "ring-planet mesh phase relative to sun-planet (default 0)"),
        "sun_mesh": ("table", "", "excitation of each sun-planet mesh"),
        "ring_mesh": ("table", "", "excitation of each ring-planet mesh"),
        "sun_tooth": ("table", "", "tooth geometry of each sun-planet mesh for the contact model"
                      " ([planetary.sun_tooth], TOOTH_KEYS; pinion = sun, gear = planet; optional)"),
        "ring_tooth": ("table", "", "tooth geometry of each ring-planet mesh for the contact model"
                       " ([planetary.ring_tooth], TOOTH_KEYS; pairs [ring, planet], the ring's tip"
                       " radius its inner one; optional)"),
    },
    "motor": {
        "body": ("str", "", "body the motor drives"),
        "torque": ("num", "N m", "mean drive torque Tbar_d"),
        "ripple": ("arr", "", "ripple ratios Ta_k / Tbar per harmonic (default [0])"),
        "ripple_phase": ("arr", "rad", "ripple phases gamma_k (default 0)"),
        "ze": ("num", "", "ripple order Ze (real; default 12)"),
        "regen_torque": ("num", "N m", "mean torque after t_star (default torque)"),
        "t_star": ("num", "s", "torque reversal instant (inf: none; default inf)"),
        "ramp": ("num", "s", "reversal ramp time (0: step; default 0)"),
        "ripple_map_torque": ("arr", "N m", "ripple map: |T| breakpoints, ascending (optional)"),
        "ripple_map_ratio": ("arr", "", "ripple map: first-harmonic Ta/Tbar at those |T| (optional)"),
    },
    "load": {"body": ("str", "", "body that takes the balanced mean output torque (drive-mode model)")},
    "damping": {
        "alpha": ("num", "1/s", "Rayleigh mass-proportional"),
        "beta": ("num", "s", "Rayleigh stiffness-proportional; mesh c = beta kbar, shaft c = beta k"),
    },
}
#: Keys each table must have (the others are optional, with the defaults their comments give).
GRAPH_REQUIRED = {
    "body": ("name", "inertia"),
    "mesh": ("name", "bodies", "teeth", "base_radius_m", "half_backlash", "kbar", "dbar"),
    "shaft": ("name", "bodies", "stiffness"),
    "planetary": ("name", "sun", "ring", "carrier", "planets", "teeth_sun", "teeth_planet", "teeth_ring",
                  "module_m", "pressure_angle_rad", "planet_inertia", "half_backlash", "sun_mesh",
                  "ring_mesh"),
    "motor": ("body", "torque"),
    "load": ("body",),
    "damping": ("alpha", "beta"),
}
#: Tables written ``[[NAME]]``, one per body, mesh, shaft or stage; any of them makes a file a graph.
ARRAYS_OF_TABLES = ("body", "mesh", "shaft", "planetary")
#: Tables written once, ``[NAME]``.
SINGLE_TABLES = ("motor", "load", "damping", "source")


__all__ = ["ARRAYS_OF_TABLES", "EXCITATION_KEYS", "GRAPH_REQUIRED", "GRAPH_SCHEMA", "SINGLE_TABLES",
           "TOOTH_KEYS", "TOOTH_NONNEGATIVE", "TOOTH_REQUIRED", "TOOTH_SHAPES"]
