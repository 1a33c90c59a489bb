"""Writing a coupled train back to its file form (``jaxgear config --config FILE`` on a
file with ``[[rotor]]`` tables): every table and key that :mod:`jaxgear.io.rotor_toml`
reads, each value at full precision, so that the text reads back to the same train."""

from __future__ import annotations

import numpy as np

from ..model.coupled import Disc, Gear
from ..model.coupled.parts import BEARING_TERMS


def _num(v) -> str:
    return repr(float(np.asarray(v)))


def _arr(v) -> str:
    return "[" + ", ".join(_num(x) for x in np.asarray(v, float).ravel()) + "]"


def _str(v) -> str:
    return '"' + str(v).replace("\\", "\\\\").replace('"', '\\"') + '"'


def _bearing_lines(b) -> list[str]:
    """Named terms where the matrices hold only those; else the full matrices."""
    out = []
    for field, letter in (("stiffness", "k"), ("damping", "c")):
        a = np.asarray(getattr(b, field), float)
        named = np.zeros((6, 6))
        terms = []
        for key, (idx, _) in BEARING_TERMS.items():
            cells = idx if isinstance(idx[0], tuple) else (idx,)
            value = a[cells[0]]
            if value != 0.0 and all(a[c] == value for c in cells):
                terms.append(f"{letter}{key} = {_num(value)}")
                for c in cells:
                    named[c] = value
        if np.array_equal(named, a):
            out += terms
        else:
            rows = ", ".join(_arr(r) for r in a)
            out.append(f"{field}_matrix = [{rows}]")
    return out


def rotor_to_toml(train) -> str:
    """The TOML text of a :class:`jaxgear.model.coupled.CoupledTrain` (SI units)."""
    lines = [f"# {train.name}: coupled gear train (docs/coupled.md), SI units", f"name = {_str(train.name)}",
             f"modal_cutoff_hz = {_num(train.modal_cutoff_hz)}", ""]
    m = train.motor
    lines += ["[motor]", f"body = {_str(train.motor_body)}", f"torque = {_num(m.torque)}",
              f"ripple = {_arr(m.ripple)}", f"ripple_phase = {_arr(m.ripple_phase)}", f"ze = {_num(m.ze)}", ""]
    if train.load_body is not None:
        lines += ["[load]", f"body = {_str(train.load_body)}"]
        if train.driveline_stiffness is not None:
            lines.append(f"driveline_stiffness = {_num(train.driveline_stiffness)}")
        lines.append("")
    lines += ["[damping]", f"alpha = {_num(train.alpha)}", f"beta = {_num(train.beta)}", ""]
    materials = {}
    for r in train.rotors:
        for mt in r.materials():
            materials.setdefault(mt.name, mt)
    for mt in materials.values():
        lines += ["[[material]]", f"name = {_str(mt.name)}", f"density = {_num(mt.density)}",
                  f"young = {_num(mt.young)}", f"shear = {_num(mt.shear)}", ""]
    for r in train.rotors:
        names = [mt.name for mt in r.materials()]
        mat = _str(names[0]) if len(set(names)) == 1 else "[" + ", ".join(_str(n) for n in names) + "]"
        lines += ["[[rotor]]", f"name = {_str(r.name)}", f"stations_m = {_arr(r.stations)}",
                  f"outer_diameter_m = {_arr(r.outer_diameter)}", f"inner_diameter_m = {_arr(r.inner_diameter)}",
                  f"material = {mat}", f"position_m = {_arr(r.position)}", f"z0_m = {_num(r.z0)}", ""]
    for b in train.bodies:
        kind = "gear" if isinstance(b, Gear) else "disc"
        assert isinstance(b, (Gear, Disc))
        lines += [f"[[{kind}]]", f"name = {_str(b.name)}", f"rotor = {_str(b.rotor)}", f"node = {int(b.node)}",
                  f"mass = {_num(b.mass)}", f"polar = {_num(b.polar)}", f"diametral = {_num(b.diametral)}"]
        if kind == "gear":
            lines += [f"teeth = {int(b.teeth)}", f"base_radius_m = {_num(b.base_radius)}"]
            if b.internal:
                lines.append("internal = true")
        lines.append("")
    for b in train.bearings:
        lines += ["[[bearing]]", f"name = {_str(b.name)}", f"rotor = {_str(b.rotor)}", f"node = {int(b.node)}"]
        lines += _bearing_lines(b) + [""]
    for mesh in train.meshes:
        ex = mesh.excitation
        lines += ["[[mesh]]", f"name = {_str(mesh.name)}", f"gears = [{_str(mesh.gears[0])}, {_str(mesh.gears[1])}]",
                  f"pressure_angle_rad = {_num(mesh.pressure_angle)}", f"helix_angle_rad = {_num(mesh.helix_angle)}",
                  f"hand = {_str(mesh.hand)}", f"phase = {_num(mesh.phase)}",
                  f"half_backlash = {_num(mesh.half_backlash)}",
                  f"kbar = {_num(ex.kbar)}", f"kappa = {_arr(ex.kappa)}", f"phi = {_arr(ex.phi)}",
                  f"dbar = {_num(ex.dbar)}", f"delta = {_arr(ex.delta)}", f"psi = {_arr(ex.psi)}",
                  f"upsilon = {_arr(ex.upsilon)}", f"theta = {_arr(ex.theta)}"]
        if ex.load is not None:
            lines.append(f"load = {_num(ex.load)}")
        lines.append("")
    return "\n".join(lines)


__all__ = ["rotor_to_toml"]
