"""The paper's example system (Donmez & Kahraman 2024, Tables 1-4) as built-in data.

Tables are transcribed in the paper's units (mm, um, N/um, rad) and converted to SI
here, once. ``paper_train("A", 200)`` builds the drivetrain of Fig. 2.

Driveline stiffness: the paper prints kt = 16.8 kN/rad "resulting in fd = 45 Hz",
but with these inertias 16.8 kN m/rad gives fd = 14.2 Hz. The preset honours
fd (default 45 Hz) and computes kt from it (about 168 kN m/rad); see docs/model.md 7.
"""

from __future__ import annotations

import math

import equinox as eqx
import numpy as np

from .._errors import ParameterError
from .drivetrain import Drivetrain, base_radius
from .leaves import _leaf
from .mechanics import driveline_stiffness_for_frequency
from .mesh_excitation import MeshExcitation
from .motor import Motor

UM = 1e-6
N_PER_UM = 1e6

#: Table 1 geometry (mm and degrees as printed), gears 1-4.
TABLE1 = {
    "teeth": (20, 82, 33, 81),
    "transverse_module_mm": (3.175, 3.175, 3.0, 3.0),
    "transverse_pressure_angle_deg": (25.0, 25.0, 25.0, 25.0),
    "helix_angle_deg": (29.0, 29.0, 29.0, 29.0),
    "major_diameter_mm": (68.89, 265.7, 104.0, 248.0),
    "minor_diameter_mm": (56.84, 253.6, 92.7, 236.7),
    "tooth_thickness_mm": (4.61, 4.61, 4.36, 4.36),
    "face_width_mm": (40.0, 40.0, 38.0, 38.0),
    "center_distance_mm": (161.93, 171.00),
    "total_backlash_mm": (0.338, 0.240),
}

#: Inertias (kg m^2) of Sec. 2.2.
INERTIAS = {"I1": 0.012, "I23": 0.129, "I4": 0.1}

#: Rayleigh damping sets: (alpha 1/s, beta s). Sec. 2.2 (steady) and Sec. 4 (transient).
DAMPING = {"steady": (479.0, 1.4e-7), "transient": (10.0, 28e-7)}

#: The paper's figures: the steady-state studies (Figs. 2-12) and the drive-regen transients
#: of Sec. 4 (Figs. 13-15), by the names ``jaxgear reproduce`` takes.
STEADY_FIGURES = ("fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10", "fig11",
                  "fig12")
TRANSIENT_FIGURES = ("fig13", "fig14", "fig15")

#: Driveline mode frequency of Sec. 4 (Hz).
DRIVELINE_FREQUENCY_HZ = 45.0

#: Table 3 tooth modifications (um): profile crown and lead crown per mesh.
TABLE3 = {
    "A": {"profile_crown_um": (0.0, 0.0), "lead_crown_um": (0.0, 0.0)},
    "B": {"profile_crown_um": (5.0, 7.0), "lead_crown_um": (5.0, 7.0)},
    "C": {"profile_crown_um": (10.0, 14.0), "lead_crown_um": (10.0, 14.0)},
}

# Tables 2 and 4: per (train, torque N m), per mesh:
# kbar N/um, kappa N/um, phi rad, dbar um, delta um, psi rad, upsilon um, theta rad.
_Z3 = (0.0, 0.0, 0.0)
EXCITATION_TABLES = {
    ("A", 70.0): (
        dict(kbar=629, kappa=(13.07, 4.34, 2.84), phi=(0.25, -1.14, 0.64),
             dbar=3.87, delta=(0.08, 0.03, 0.02), psi=(-2.89, 2.00, -2.50),
             upsilon=_Z3, theta=_Z3),
        dict(kbar=762, kappa=(14.07, 2.1, 1.01), phi=(-1.44, -1.92, 2.00),
             dbar=8.39, delta=(0.16, 0.02, 0.01), psi=(1.70, 1.25, -1.12),
             upsilon=_Z3, theta=_Z3),
    ),
    ("A", 200.0): (
        dict(kbar=668, kappa=(12.89, 1.19, 2.84), phi=(0.24, -0.14, 0.77),
             dbar=10.41, delta=(0.20, 0.02, 0.04), psi=(-2.90, 3.04, -2.37),
             upsilon=_Z3, theta=_Z3),
        dict(kbar=831, kappa=(11.43, 4.74, 1.79), phi=(-1.55, -1.33, -0.91),
             dbar=21.98, delta=(0.30, 0.13, 0.05), psi=(1.59, 1.81, 2.22),
             upsilon=_Z3, theta=_Z3),
    ),
    ("B", 200.0): (
        dict(kbar=661, kappa=(12.84, 2.89, 5.24), phi=(0.27, -0.78, 0.71),
             dbar=10.51, delta=(0.20, 0.05, 0.08), psi=(-2.88, 2.36, -2.43),
             upsilon=(0.26, 0.02, 0.08), theta=(0.26, -0.09, 0.68)),
        dict(kbar=826, kappa=(14.89, 1.96, 1.94), phi=(1.88, -1.02, -0.77),
             dbar=22.14, delta=(0.40, 0.06, 0.05), psi=(-1.27, 2.12, 2.37),
             upsilon=(0.30, 0.08, 0.02), theta=(1.87, -0.99, -0.83)),
    ),
    ("C", 200.0): (
        # the extracted text runs j = 1, kbar = 632 and kappa_1 = 2.93 together ("j =16322.93");
        # Eq. (9) confirms 2.93 N/um: kbar delta_1 / dbar = 632 x 0.05 / 10.99 = 2.88
        dict(kbar=632, kappa=(2.93, 10.15, 7.04), phi=(-2.89, -1.04, -2.23),
             dbar=10.99, delta=(0.05, 0.18, 0.12), psi=(0.26, 2.10, 0.91),
             upsilon=(0.19, 0.21, 0.12), theta=(0.26, -1.00, -2.19)),
        dict(kbar=815, kappa=(15.03, 1.02, 2.35), phi=(-1.46, -1.39, 1.70),
             dbar=22.42, delta=(0.41, 0.03, 0.07), psi=(1.68, 1.76, -1.44),
             upsilon=(0.63, 0.09, 0.06), theta=(-1.47, -1.37, 1.68)),
    ),
}

TRAINS = ("A", "B", "C")


def available_tables() -> list[tuple[str, float]]:
    """(train, torque N m) pairs that the paper tabulates."""
    return sorted(EXCITATION_TABLES)


def paper_radii() -> np.ndarray:
    """Base radii r1..r4 (m) from Table 1: ``m_t Z cos(alpha_t) / 2``."""
    return np.array([
        float(base_radius(m * 1e-3, z, math.radians(a)))
        for m, z, a in zip(TABLE1["transverse_module_mm"], TABLE1["teeth"],
                           TABLE1["transverse_pressure_angle_deg"])
    ])


def table_mesh(train: str, torque: float, mesh: int) -> MeshExcitation:
    """Mesh ``mesh`` (1 or 2) excitation of Table 2/4, in SI units, with its load Fbar_j."""
    d = _table(train, torque)[mesh - 1]
    r1, r2, r3, _ = paper_radii()
    load = torque / r1 if mesh == 1 else torque * r2 / (r1 * r3)
    return MeshExcitation(
        kbar=d["kbar"] * N_PER_UM, kappa=np.array(d["kappa"]) * N_PER_UM, phi=d["phi"],
        dbar=d["dbar"] * UM, delta=np.array(d["delta"]) * UM, psi=d["psi"],
        upsilon=np.array(d["upsilon"]) * UM, theta=d["theta"], load=float(load), name=f"mesh{mesh}",
    )


def _table(train: str, torque: float):
    key = (str(train).upper(), float(torque))
    if key not in EXCITATION_TABLES:
        have = ", ".join(f"{t} at {q:g} N m" for t, q in available_tables())
        raise ParameterError(
            f"train = {train!r}, torque = {torque!r} N m: the paper tabulates only {have}"
        )
    return EXCITATION_TABLES[key]


def paper_train(train: str = "A", torque: float = 200.0, *, damping: str = "steady",
                ripple: float = 0.0, ze: float = 12.0,
                fd_hz: float = DRIVELINE_FREQUENCY_HZ) -> Drivetrain:
    """The paper's example drivetrain with gear train ``train`` at ``torque``.

    Args:
        train: "A" (unmodified), "B" or "C" (Table 3 crowns).
        torque: mean motor torque Tbar (N m): 70 or 200 for A, 200 for B and C.
        damping: "steady" (alpha = 479 1/s, beta = 1.4e-7 s) or "transient"
            (alpha = 10 1/s, beta = 28e-7 s).
        ripple: first-harmonic ripple ratio That = Ta/Tbar.
        ze: ripple order Ze.
        fd_hz: driveline mode frequency that sets kt (Hz).
    """
    if damping not in DAMPING:
        raise ParameterError(f"damping = {damping!r}: choose one of {sorted(DAMPING)}")
    alpha, beta = DAMPING[damping]
    meshes = (table_mesh(train, torque, 1), table_mesh(train, torque, 2))
    system = Drivetrain(
        I1=INERTIAS["I1"], I23=INERTIAS["I23"], I4=INERTIAS["I4"],
        radii=paper_radii(),
        half_backlash=np.array(TABLE1["total_backlash_mm"]) * 1e-3 / 2,
        meshes=meshes,
        motor=Motor(torque=float(torque), ripple=ripple, ze=ze),
        kt=16.8e3 * 10,  # first guess; replaced below so that the driveline mode is fd
        alpha=alpha, beta=beta, teeth=TABLE1["teeth"],
    )
    return with_driveline_frequency(system, fd_hz)


def with_driveline_frequency(system: Drivetrain, fd_hz: float) -> Drivetrain:
    """``system`` with kt set so that the 3-DOF driveline mode is at ``fd_hz`` (Hz)."""
    kt = driveline_stiffness_for_frequency(system, fd_hz)
    # an array leaf, not a float (static under jit: each train's kt compiled its own programs)
    return eqx.tree_at(lambda s: s.kt, system, _leaf(kt))
