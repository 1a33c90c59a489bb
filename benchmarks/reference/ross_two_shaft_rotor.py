"""ROSS 3.x reference model of the "two-shaft-rotor" geared system.

Run with the separate ROSS environment, never with jaxgear's own::

    /work/rossenv/bin/python benchmarks/reference/ross_two_shaft_rotor.py [--out PATH]

(the environment is ``python3.13 -m venv /work/rossenv &&
/work/rossenv/bin/pip install ross-rotordynamics==3.1.0``; ROSS 3.1 needs
Python >= 3.13).

ROSS (https://github.com/petrobras/ross) is used here only as an independent
validation peer for jaxgear's coupled lateral-torsional-axial model. It is NOT a
dependency of jaxgear: nothing in the ``jaxgear`` package imports it, and the
tests only read the JSON this script writes
(default ``tests/data/ross_two_shaft_rotor.json``).

The model (exactly as specified for jaxgear's check):

* two solid steel shafts (rho 7810 kg/m^3, E 211 GPa, G 81.2 GPa, so
  nu = E/(2G) - 1 = 0.29926), 200 mm long, 40 mm diameter, four 50 mm
  Timoshenko elements each (ROSS ``ShaftElement``, 6 DOF per node, shear
  coefficient after Cowper, rotary inertia and gyroscopic terms on);
* a ``BearingElement`` at both ends (local nodes 0 and 4) of each shaft:
  kxx = kyy = 1e8 N/m, no cross terms, no damping, kzz = 0; ROSS bearings have
  no tilting or torsional terms at all. No tiny stiffness is added anywhere:
  ROSS inverts only the mass matrix, the three rigid-body modes (axial
  translation of each shaft, the common rotation of the gear train) come out
  at |lambda| ~ 1e-3 rad/s and ROSS drops them (|lambda| < 0.1 rad/s);
* a spur ``GearElement`` at mid-span (local node 2) of each shaft, module 2 mm,
  pressure angle 20 deg, base radius m Z cos(20 deg) / 2: pinion Z = 25
  (m 0.110411 kg, Ip 5.658578e-5, Id 3.197326e-5 kg m^2) on the driving shaft,
  wheel Z = 73 (m 2.418743 kg, Ip 6.928489e-3, Id 3.544869e-3 kg m^2) on the
  driven shaft;
* ``MultiRotor`` coupling with a constant mesh stiffness of 4e8 N/m, no mesh
  damping, ``orientation_angle = 0`` (line of centres along x).

Speed: ``MultiRotor.run_modal(speed)`` takes the driving (pinion) shaft speed
in rad/s. The driven shaft's gyroscopic matrix is multiplied by
``-gear_ratio`` with ``gear_ratio = Z_pinion / Z_wheel = 25/73``: the wheel
shaft spins at 3000 * 25/73 = 1027.4 rpm in the opposite sense (about -z).

Outputs per speed (0 and 3000 rpm): all 57 non-rigid natural frequencies in Hz
(undamped system: wn = |lambda| and wd = Im(lambda) agree to round-off; both
are stored), each with energy shares computed from ROSS's own M and K
matrices and eigenvectors, a character label and, at speed, the whirl
direction of each shaft relative to that shaft's own spin (see NOTES below,
also written into the JSON).

Caveat for the comparison: with isotropic bearings and axisymmetric shafts the
frequencies do not depend on the direction of the line of action in the x-y
plane, on its flank (+-sin 20 deg), on the sign with which either gear's
rotation enters the mesh deflection, nor on whether the wheel shaft co- or
counter-rotates (checked to 1e-13 with an independent assembly). They do depend
on the base radii, the mesh stiffness, the gear masses (on x, y and z) and
inertias, and the shaft element. The line-of-action convention shows only in
the eigenvector data (lateral_x / lateral_y = tan^2(20 deg) for mesh-coupled
modes, orbit direction 70 deg).
"""

from __future__ import annotations

import argparse
import json
import re
import warnings
from pathlib import Path

import numpy as np



def _import_ross_quietly():
    """Import ross; its dependency ccp/CoolProp prints a REFPROP notice from C."""
    import os
    import sys

    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            import ross
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, devnull):
            os.close(fd)
    return ross


rs = _import_ross_quietly()

RPM = np.pi / 30.0
PRESSURE_ANGLE = np.deg2rad(20.0)
MODULE = 2e-3
Z_PINION, Z_WHEEL = 25, 73
MESH_STIFFNESS = 4e8
BEARING_STIFFNESS = 1e8
SPEEDS_RPM = (0.0, 3000.0)
DOF_NAMES = ("x", "y", "z", "alpha", "beta", "theta")
GROUPS = {
    "lateral_x": ("x",),
    "lateral_y": ("y",),
    "axial": ("z",),
    "tilt": ("alpha", "beta"),
    "torsion": ("theta",),
}
NOTES = {
    "kinetic_energy_share": (
        "Re(q_g^H (M q)_g) / (q^H M q) for the rows g of each DOF group (M from ROSS, "
        "without gyroscopic terms); lateral_x + lateral_y + tilt, axial and torsion are "
        "exact splits (M does not couple them), the split of lateral between x, y and tilt "
        "carries the x-beta / y-alpha cross terms of the consistent mass matrix"
    ),
    "strain_energy_share": (
        "q^H K_part q / q^H K q with K_part the mesh (k c c^T), the bearings, or the shaft "
        "elements' bending+shear (x, y, alpha, beta), axial (z) or torsion (theta) blocks; "
        "they sum to 1"
    ),
    "per_shaft": (
        "kinetic_energy_share: share of the kinetic energy on that shaft's DOFs (gear "
        "included); lateral_kinetic_energy_share: its x, y, alpha, beta part (of the whole "
        "mode's kinetic energy); orbit_major_axis_deg_from_x: the direction of the "
        "translational motion (sum over the shaft's nodes), 70 deg = the mesh line of "
        "action (sin 20, cos 20), 160 deg = perpendicular to it; whirl_index: +1 circular "
        "forward (with that shaft's own spin: +z for the pinion shaft, -z for the wheel "
        "shaft), -1 circular backward, 0 planar"
    ),
    "ross_whirl_about_plus_z": (
        "ROSS's own ModalResults.whirl_direction(): it judges every node's orbit against "
        "+z, i.e. against the pinion's spin for both shafts, and says Mixed unless all "
        "nodes of both shafts agree; use per_shaft.whirl instead"
    ),
    "degenerate_with": (
        "indices of modes at the same frequency (relative 1e-7): in such a pair only the "
        "sum of the shares is meaningful"
    ),
}
DEFAULT_OUT = Path(__file__).resolve().parents[2] / "tests/data/ross_two_shaft_rotor.json"


def build_model():
    """Return (multi_rotor, pinion_shaft_rotor, wheel_shaft_rotor)."""
    steel = rs.Material(name="jaxgear_steel", rho=7810.0, E=211e9, G_s=81.2e9)

    def shaft_rotor(gear):
        shaft = [
            rs.ShaftElement(
                L=0.05,
                idl=0.0,
                odl=0.04,
                material=steel,
                shear_effects=True,
                rotary_inertia=True,
                gyroscopic=True,
                shear_method_calc="cowper",
            )
            for _ in range(4)
        ]
        bearings = [
            rs.BearingElement(n=n, kxx=BEARING_STIFFNESS, kyy=BEARING_STIFFNESS, cxx=0)
            for n in (0, 4)
        ]
        return rs.Rotor(shaft, [gear], bearings)

    pinion = rs.GearElement(
        n=2,
        m=0.110411,
        Id=3.197326e-5,
        Ip=5.658578e-5,
        n_teeth=Z_PINION,
        base_diameter=MODULE * Z_PINION * np.cos(PRESSURE_ANGLE),
        pr_angle=PRESSURE_ANGLE,
    )
    wheel = rs.GearElement(
        n=2,
        m=2.418743,
        Id=3.544869e-3,
        Ip=6.928489e-3,
        n_teeth=Z_WHEEL,
        base_diameter=MODULE * Z_WHEEL * np.cos(PRESSURE_ANGLE),
        pr_angle=PRESSURE_ANGLE,
    )
    r1, r2 = shaft_rotor(pinion), shaft_rotor(wheel)
    multi = rs.MultiRotor(
        r1,
        r2,
        coupled_nodes=(2, 2),
        gear_mesh_stiffness=MESH_STIFFNESS,
        orientation_angle=0.0,
        mesh_damping_ratio=0.0,
    )
    return multi, r1, r2


def _dof(node, name, ndof_node=6):
    return ndof_node * node + DOF_NAMES.index(name)


def _shares(q, mat, dofs):
    """Share of the quadratic form q^H mat q carried by the rows in dofs."""
    total = np.real(np.vdot(q, mat @ q))
    part = np.real(np.vdot(q[dofs], (mat @ q)[dofs]))
    return float(part / total)


def _orbit(q, nodes, spin_sign):
    """Whirl index and principal direction of one shaft's translational orbits.

    x(t) = Re(a e^{i w t}), y(t) = Re(b e^{i w t}), w > 0: the orbit turns about
    +z when Im(a conj(b)) > 0. Summed over the shaft's nodes and normalised by
    sum (|a|^2 + |b|^2) / 2, the index is +1 for circular orbits turning with
    the shaft's spin (forward), -1 against it (backward), 0 for straight lines.
    The direction is the major axis of sum Re(u u^H), u = (a, b), in degrees
    from +x in [0, 180); the planarity is minor/major of that sum.
    """
    S = np.zeros((2, 2))
    num = 0.0
    for n in nodes:
        u = np.array([q[_dof(n, "x")], q[_dof(n, "y")]])
        S += np.real(np.outer(u, np.conj(u)))
        num += np.imag(u[0] * np.conj(u[1]))
    den = 0.5 * np.trace(S)
    if den == 0.0:
        return 0.0, None, None
    w, v = np.linalg.eigh(S)
    ang = float(np.rad2deg(np.arctan2(v[1, -1], v[0, -1])) % 180.0)
    return float(spin_sign * num / den), ang, float(np.sqrt(max(w[0], 0) / w[-1]))


def analyse(multi, speed_rpm):
    speed = speed_rpm * RPM
    modal = multi.run_modal(speed, num_modes=2 * multi.ndof, sparse=False)
    ev = modal.evalues
    vecs = modal.evectors
    keep = np.where(ev.imag > 0)[0]  # one of each conjugate pair, ROSS order (by wd)
    whirl_ross = modal.whirl_direction()

    M = multi.M(0, speed)
    K = multi.K(speed, speed)
    C = multi.C(speed, speed)
    G = multi.G()
    ndof = multi.ndof
    nodes_pinion = list(range(0, 5))
    nodes_wheel = [int(n) for n in multi.driven_nodes]

    # mesh deflection vector (coupling matrix = outer(c, c) in ROSS)
    dofs_mesh = [
        *multi.mesh.driving_gear.dof_global_index.values(),
        *multi.mesh.driven_gear.dof_global_index.values(),
    ]
    w_c, v_c = np.linalg.eigh(multi.coupling_matrix)
    c_vec = np.zeros(ndof)
    c_vec[dofs_mesh] = v_c[:, -1] * np.sqrt(w_c[-1])
    # shaft elements alone: their matrices do not couple bending, axial, torsion
    K_shaft = np.zeros((ndof, ndof))
    for elm in multi.shaft_elements:
        d = list(elm.dof_global_index.values())
        K_shaft[np.ix_(d, d)] += elm.K()
    shaft_groups = {
        "bending_shear": [_dof(n, d) for n in multi.nodes for d in ("x", "y", "alpha", "beta")],
        "axial": [_dof(n, "z") for n in multi.nodes],
        "torsion": [_dof(n, "theta") for n in multi.nodes],
    }
    bearing_dofs = [
        _dof(int(b.n), d) for b in multi.bearing_elements for d in ("x", "y")
    ]

    modes = []
    for rank, i in enumerate(keep):
        lam = ev[i]
        q = vecs[:ndof, i]
        resid = np.linalg.norm((lam**2 * M + lam * (C + speed * G) + K) @ q) / (
            np.linalg.norm(K @ q) + abs(lam) ** 2 * np.linalg.norm(M @ q)
        )
        kin = {
            g: _shares(
                q,
                M,
                [_dof(n, d) for n in multi.nodes for d in names],
            )
            for g, names in GROUPS.items()
        }
        u_tot = np.real(np.vdot(q, K @ q))
        u_mesh = MESH_STIFFNESS * abs(c_vec @ q) ** 2 / u_tot
        u_brg = BEARING_STIFFNESS * np.sum(np.abs(q[bearing_dofs]) ** 2) / u_tot
        strain = {"mesh": u_mesh, "bearings": u_brg}
        for g, d in shaft_groups.items():
            strain["shaft_" + g] = np.real(np.vdot(q[d], K_shaft[np.ix_(d, d)] @ q[d])) / u_tot
        per_shaft = {}
        for name, nodes, spin in (
            ("pinion_shaft", nodes_pinion, +1.0),
            ("wheel_shaft", nodes_wheel, -1.0),
        ):
            all_dofs = [6 * n + k for n in nodes for k in range(6)]
            lat_dofs = [_dof(n, d) for n in nodes for d in ("x", "y", "alpha", "beta")]
            widx, ang, planarity = _orbit(q, nodes, spin)
            lat_share = _shares(q, M, lat_dofs)
            d = {
                "kinetic_energy_share": round(_shares(q, M, all_dofs), 6),
                "lateral_kinetic_energy_share": round(lat_share, 6),
                "orbit_major_axis_deg_from_x": None if ang is None else round(ang, 3),
                "orbit_minor_over_major": None if planarity is None else round(planarity, 6),
            }
            if speed_rpm > 0:
                d["whirl_index"] = round(widx, 6)
                if lat_share < 0.02:
                    d["whirl"] = "n/a (no lateral motion)"
                elif abs(widx) < 0.05:
                    d["whirl"] = "planar"
                else:
                    d["whirl"] = "forward" if widx > 0 else "backward"
            per_shaft[name] = d
        entry = {
            "index": rank,
            "wn_hz": float(abs(lam) / (2 * np.pi)),
            "wd_hz": float(lam.imag / (2 * np.pi)),
            "eigen_residual": float(resid),
            "kinetic_energy_share": {k: round(v, 6) for k, v in kin.items()},
            "strain_energy_share": {k: round(float(v), 6) for k, v in strain.items()},
            "per_shaft": per_shaft,
            "ross_mode_type": modal.shapes[i].mode_type,
            "ross_whirl_about_plus_z": (
                None if whirl_ross[i] is None else str(whirl_ross[i])
            ),
        }
        entry["label"] = _label(entry)
        modes.append(entry)

    _mark_degenerate(modes)
    wn = np.array([m["wn_hz"] for m in modes])
    wd = np.array([m["wd_hz"] for m in modes])
    assert np.all(np.diff(wn) >= -1e-9 * wn[1:]), "ROSS order is by wd; wn must be sorted too"
    return {
        "speed_rpm_pinion_shaft": speed_rpm,
        "speed_rpm_wheel_shaft": -speed_rpm * multi.mesh.gear_ratio,
        "speed_rad_s_passed_to_run_modal": speed,
        "n_modes": len(modes),
        "wn_hz": [float(v) for v in wn],
        "wd_hz": [float(v) for v in wd],
        "max_abs_wn_minus_wd_hz": float(np.max(np.abs(wn - wd))),
        "modes": modes,
    }


def _label(e):
    kin = e["kinetic_energy_share"]
    lat = kin["lateral_x"] + kin["lateral_y"] + kin["tilt"]
    ps, ws = e["per_shaft"]["pinion_shaft"], e["per_shaft"]["wheel_shaft"]
    if ps["kinetic_energy_share"] > 0.9:
        where = "pinion shaft"
    elif ws["kinetic_energy_share"] > 0.9:
        where = "wheel shaft"
    else:
        where = "both shafts"
    if kin["axial"] > 0.9:
        kind = "axial"
    elif kin["torsion"] > 0.9:
        kind = "torsional"
    elif kin["torsion"] > 0.02:
        kind = "coupled lateral-torsional"
    else:
        kind = "lateral"
    if lat > 0.2:
        main = ps if ps["lateral_kinetic_energy_share"] >= ws["lateral_kinetic_energy_share"] else ws
        ang = main["orbit_major_axis_deg_from_x"]
        extra = []
        if ang is not None and main["orbit_minor_over_major"] < 0.2:
            extra.append(f"along {ang:.0f} deg")
        if kin["tilt"] > 0.5 * lat:
            extra.append("tilt-dominated")
        if extra:
            kind += " (" + ", ".join(extra) + ")"
    label = f"{kind}, {where}"
    if "whirl" in ps:
        label += f"; whirl: pinion {ps['whirl']}, wheel {ws['whirl']}"
    return label


def _mark_degenerate(modes, rtol=1e-7):
    for a, b in zip(modes, modes[1:]):
        if abs(a["wn_hz"] - b["wn_hz"]) <= rtol * b["wn_hz"]:
            a.setdefault("degenerate_with", []).append(b["index"])
            b.setdefault("degenerate_with", []).append(a["index"])
    for m in modes:
        if "degenerate_with" in m:
            # the direction of one partner is arbitrary (not even reproducible)
            m["label"] = re.sub(r"along \d+ deg(, )?", "", m["label"]).replace(" ()", "")
            m["label"] += (
                " [repeated frequency: how the eigenvector splits between its partners"
                " (x/y planes or the two shafts) is arbitrary]"
            )


def model_description(multi, r1):
    el = r1.shaft_elements[0]
    g1, g2 = multi.mesh.driving_gear, multi.mesh.driven_gear
    return {
        "dof_order_per_node": list(DOF_NAMES),
        "dof_meaning": {
            "x": "lateral translation along x (the line of centres)",
            "y": "lateral translation along y",
            "z": "axial translation",
            "alpha": "rotation about +x (alpha = -dy/dz in the shape functions)",
            "beta": "rotation about +y (beta = +dx/dz)",
            "theta": "torsion, rotation about +z",
        },
        "global_dof_index": "6 * node + position in dof_order_per_node",
        "n_dof": int(multi.ndof),
        "nodes": {
            "pinion_shaft (driving)": list(range(0, 5)),
            "wheel_shaft (driven)": [int(n) for n in multi.driven_nodes],
            "z_positions_m": [0.0, 0.05, 0.1, 0.15, 0.2],
            "bearings": [int(b.n) for b in multi.bearing_elements],
            "pinion_gear": int(g1.n),
            "wheel_gear": int(g2.n),
        },
        "shaft_element": {
            "L_m": el.L,
            "diameter_m": el.odl,
            "material": {"rho": el.material.rho, "E": el.material.E, "G": el.material.G_s,
                         "nu": el.material.Poisson},
            "shear_method": el.shear_method_calc,
            "kappa": el.kappa,
            "phi": el.phi,
        },
        "gears": {
            "pinion": {"Z": g1.n_teeth, "m": g1.m, "Ip": g1.Ip, "Id": g1.Id,
                       "base_radius_m": g1.base_radius, "pitch_radius_m": g1.pitch_diameter / 2},
            "wheel": {"Z": g2.n_teeth, "m": g2.m, "Ip": g2.Ip, "Id": g2.Id,
                      "base_radius_m": g2.base_radius, "pitch_radius_m": g2.pitch_diameter / 2},
            "pressure_angle_deg": float(np.rad2deg(multi.mesh.pressure_angle)),
            "gear_ratio_ross": multi.mesh.gear_ratio,
            "orientation_angle_rad": float(multi.mesh.orientation_angle),
        },
        "mesh": {
            "stiffness_N_per_m": MESH_STIFFNESS,
            "damping": 0.0,
            "deflection": (
                "delta = sin(pa)*(x_p - x_w) + cos(pa)*(y_p - y_w) + rb_p*theta_p - rb_w*theta_w;"
                " K_mesh = k * outer(c, c) on [x,y,z,alpha,beta,theta]_pinion + [..]_wheel"
            ),
            "c_vector_pinion": _c_vector(multi)[0],
            "c_vector_wheel": _c_vector(multi)[1],
        },
        "bearings": {"kxx": BEARING_STIFFNESS, "kyy": BEARING_STIFFNESS, "kxy": 0.0,
                     "kyx": 0.0, "kzz": 0.0, "tilt_and_torsion": "none (ROSS bearings are x, y, z only)",
                     "damping": 0.0},
        "rigid_body_modes_dropped": 3,
        "speed_convention": (
            "run_modal(speed) takes the pinion (driving) shaft speed in rad/s; the gyroscopic "
            "matrix of the wheel (driven) shaft is multiplied by -Z_pinion/Z_wheel, so the wheel "
            "spins about -z at 25/73 of the pinion speed; the pinion spins about +z"
        ),
    }


def _c_vector(multi):
    w, v = np.linalg.eigh(multi.coupling_matrix)
    c = v[:, -1] * np.sqrt(w[-1])
    if c[0] < 0:
        c = -c
    return [round(float(x), 12) + 0.0 for x in c[:6]], [round(float(x), 12) + 0.0 for x in c[6:]]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = ap.parse_args()

    multi, r1, _ = build_model()
    out = {
        "source": "ROSS (ross-rotordynamics) MultiRotor, benchmarks/reference/ross_two_shaft_rotor.py",
        "ross_version": rs.__version__,
        "numpy_version": np.__version__,
        "system": "two-shaft-rotor",
        "model": model_description(multi, r1),
        "notes": NOTES,
        "speeds": [analyse(multi, s) for s in SPEEDS_RPM],
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=1) + "\n")
    for res in out["speeds"]:
        print(f"{res['speed_rpm_pinion_shaft']:.0f} rpm:")
        for m in res["modes"]:
            print(f"  {m['index']:2d} {m['wn_hz']:11.3f} Hz  {m['label']}")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
