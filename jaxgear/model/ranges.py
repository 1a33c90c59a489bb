"""The validity ranges of the model's parameters (docs/model.md, "Validity ranges").

The bounds every part of a drivetrain is checked against when it is built (SI units: m,
N/m, kg m^2, N m/rad), the end of their messages (what the bound stands for), and the
checks several parts share: a mesh's tooth ratio against its base radii, and Fourier
coefficient arrays of one length.
"""

from __future__ import annotations

import numpy as np

from .._errors import ParameterError, _concrete

#: Band of mesh loads, as multiples of the load ``MeshExcitation.load`` its series were
#: computed at, over which a motor torque may use those series (docs/model.md,
#: "Validity ranges"). Between the paper's 70 and 200 N m tables (x2.86 in load) the
#: first static-TE harmonic of mesh 1 grows x2.5 and kbar by 6 %: a factor 2 off the
#: tabulated load keeps the excitation within about a factor 2 of the truth.
LOAD_BAND = (0.5, 2.0)

#: Largest static mesh deflection Fbar_j / kbar_j (m) the linear tooth-stiffness model
#: is used for (docs/model.md, "Validity ranges"): loaded teeth deflect 4-22 um in the
#: paper's tables; 100 um is several times the full-load deflection of any EV gear.
MAX_STATIC_DEFLECTION_M = 100e-6

#: Ripple ratios Ta_k / Tbar allowed per harmonic (docs/model.md, "Validity ranges").
RIPPLE_RANGE = (0.0, 1.0)

#: Largest half backlash b (m) taken for a gear mesh (docs/model.md, "Validity ranges"):
#: total backlash is 0.05-1 mm even on large-module industrial gears (the paper: 0.338 and
#: 0.240 mm); 5 mm of half backlash is no gear's, and 40 (um typed as m) is refused.
MAX_HALF_BACKLASH_M = 5e-3

#: Largest base radius (m) taken for a gear (docs/model.md, "Validity ranges"): a 10 m
#: gear is larger than the largest girth gears; a radius in mm typed as m (28.775 for
#: 28.775 mm) is refused.
MAX_BASE_RADIUS_M = 5.0

#: Mean mesh stiffness range (N/m) (docs/model.md, "Validity ranges"): 0.1 to 1e7 N/um.
#: Steel gears have 10-30 N/um per mm of face width (the paper: 629-831 N/um), plastic
#: gears about 1 N/um; below 1e5 N/m (0.1 N/um) is a stiffness in N/um typed as N/m
#: (668 for 668 N/um), above 1e13 N/m a face hundreds of metres wide.
KBAR_RANGE = (1e5, 1e13)

#: Largest unloaded transmission error harmonic (m) (docs/model.md, "Validity ranges"):
#: 1 mm is several times the profile tolerance of the coarsest gear grade; um typed as
#: m (5 for 5 um) is refused.
MAX_TRANSMISSION_ERROR_M = 1e-3

#: Smallest polar inertia (kg m^2) taken for a body (docs/model.md, "Validity ranges"): a
#: steel gear of 1 mm radius has about 6e-12 kg m^2; below 1e-12 no body of a gear train,
#: and near 1e-300 the inverse inertias of the model overflow.
MIN_INERTIA_KGM2 = 1e-12

#: Largest torsional stiffness (N m/rad) taken for a shaft (docs/model.md, "Validity
#: ranges"): a solid steel shaft 1 m across and 0.1 m long has about 8e10 N m/rad; two
#: bodies joined more stiffly than 1e12 N m/rad are one body (and far stiffer springs
#: overflow the model's matrices).
MAX_SHAFT_STIFFNESS = 1e12

#: Largest relative difference between a mesh's base-radius ratio and its tooth ratio
#: (docs/model.md, "Validity ranges"): gears in mesh share the base pitch
#: ``2 pi r_b / Z``, so ``r_b2 / r_b1 = Z2 / Z1`` exactly; 1 % leaves room for radii
#: rounded in a file (the three-stage example's are rounded to 1 um: 2e-5).
TOOTH_RATIO_TOLERANCE = 0.01


#: What the inertia and shaft-stiffness ranges stand for (the end of their messages).
INERTIA_WHY = "below that of a steel gear of 1 mm radius (6e-12 kg m^2); is the unit kg m^2?"
SHAFT_STIFFNESS_WHY = ("stiffer than any shaft (a steel shaft 1 m across, 0.1 m long: 8e10 N m/rad);"
                       " join rigidly connected gears into one body")

#: What the half-backlash and base-radius ranges stand for (the end of their messages).
HALF_BACKLASH_WHY = ("a half backlash above 5 mm is not a gear backlash (the paper's: 0.169 and"
                     " 0.12 mm); is the unit m? (um x 1e-6, mm x 1e-3)")
BASE_RADIUS_WHY = "a gear of more than 10 m; is the unit m? (mm x 1e-3)"


def check_tooth_ratio(where: str, teeth, radii, teeth_name: str = "teeth",
                      radii_name: str = "base_radius_m") -> None:
    """Refuse a mesh whose base-radius ratio ``r_b / r_a`` differs from its tooth ratio
    ``Z_b / Z_a`` by more than :data:`TOOTH_RATIO_TOLERANCE` (both share the base pitch).
    ``where`` prefixes the message; ``teeth_name``/``radii_name`` name the two fields."""
    r = _concrete(radii)
    if r is None or r.shape != (2,) or not np.all(np.isfinite(r) & (r > 0)) or min(teeth) <= 0:
        return
    rz = teeth[1] / teeth[0]
    rr = float(r[1] / r[0])
    if abs(rr / rz - 1.0) > TOOTH_RATIO_TOLERANCE:
        raise ParameterError(
            f"{where}: {teeth_name} = {list(teeth)} and {radii_name} = [{float(r[0]):.6g}, {float(r[1]):.6g}] m"
            f" disagree: the tooth ratio is {rz:.6g}, the base-radius ratio {rr:.6g} (gears in mesh"
            f" share the base pitch 2 pi r / Z, so they must agree to {TOOTH_RATIO_TOLERANCE:.0%};"
            " a radius in mm typed as m, or the wrong teeth?)")


def _check_same_length(names_values):
    """Refuse Fourier coefficient arrays (``(name, array)`` pairs) that are not 1-D arrays
    of one length (amplitudes and phases of one series, harmonic by harmonic)."""
    lengths = {n: np.shape(v) for n, v in names_values}
    shapes = set(lengths.values())
    if len(shapes) > 1:
        raise ParameterError(
            "Fourier coefficient arrays must have one length: "
            + ", ".join(f"{n} has shape {s}" for n, s in lengths.items())
        )
    for n, s in lengths.items():
        if len(s) != 1:
            raise ParameterError(f"{n} must be a 1-D array of harmonics, got shape {s}")
