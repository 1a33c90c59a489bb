"""Internal meshes on the coupled model: a star planetary stage (carrier held, the planets
on pins in bearings, the ring the output) on shafts and bearings (docs/coupled.md,
section 3: internal meshes)."""

import numpy as np
import pytest

import jaxgear as jg
from jaxgear._errors import ParameterError
from jaxgear.io.config_files import parse_config
from jaxgear.io.rotor_writer import rotor_to_toml
from jaxgear.model.coupled import Bearing, CoupledTrain, Gear, GearMesh, Material, ShaftLine
from jaxgear.model.mesh_excitation import MeshExcitation
from jaxgear.model.parts import Body

ZS, ZP, ZR, MODULE, ALPHA, N = 24, 21, 66, 2e-3, np.deg2rad(20.0), 3
RS, RP, RR = (MODULE * z * np.cos(ALPHA) / 2 for z in (ZS, ZP, ZR))
RC = MODULE * (ZS + ZP) / 2
KBAR, TORQUE, LENGTH = 4e8, 100.0, 0.06
DIAMETERS = {"sun_shaft": 0.03, "ring_shaft": 0.05, "pin": 0.02}
INERTIA = {"sun": (0.6, 0.02, 0.01), "ring": (4.08, 0.0303, 0.016), "planet": (0.27, 6e-5, 4e-5)}


def star(scale=1.0, helix=0.0, psi=None, beta=0.0):
    """Sun (motor) and ring (load) on shafts at the origin, N planets on pins at the
    carrier radius, two bearings on every shaft; E, G and the bearings times ``scale``."""
    steel = Material("steel", 7810.0, 2.11e11 * scale, 8.12e10 * scale)
    st = np.array([0.0, LENGTH / 2, LENGTH])
    psi = 2 * np.pi * np.arange(N) / N if psi is None else np.asarray(psi)
    shafts = [ShaftLine(s, st, [DIAMETERS[s]] * 2, [0.0, 0.0], steel, [0.0, 0.0]) for s in ("sun_shaft", "ring_shaft")]
    shafts += [ShaftLine(f"pin{n + 1}", st, [DIAMETERS["pin"]] * 2, [0.0, 0.0], steel,
                         [RC * np.cos(psi[n]), RC * np.sin(psi[n])]) for n in range(N)]
    bodies = [Gear("sun", "sun_shaft", 1, *INERTIA["sun"], ZS, RS),
              Gear("ring", "ring_shaft", 1, *INERTIA["ring"], ZR, RR, True)]
    bodies += [Gear(f"p{n + 1}", f"pin{n + 1}", 1, *INERTIA["planet"], ZP, RP) for n in range(N)]
    kb = 1e9 * scale
    bearings = [Bearing.from_terms(f"{s.name}_{node}", s.name, node, {"xx": kb, "yy": kb, "zz": kb * (node == 0)})
                for s in shafts for node in (0, 2)]
    ex = MeshExcitation(KBAR, [0.0], [0.0], TORQUE / (N * RS) / KBAR, [0.0], [0.0])
    meshes = []
    for n in range(N):
        meshes += [GearMesh(f"sp{n + 1}", ("sun", f"p{n + 1}"), ex, 5e-5, ALPHA, helix, "right"),
                   GearMesh(f"pr{n + 1}", (f"p{n + 1}", "ring"), ex, 6e-5, ALPHA, helix, "left")]
    return CoupledTrain(shafts, bodies, bearings, meshes, jg.Motor(torque=TORQUE), "sun", "ring", beta=beta)


def _polar(d):
    return 7810.0 * np.pi * d ** 4 / 32 * LENGTH


def torsional_star():
    """The same stage in the purely rotational model (Lin & Parker 1999) with the carrier
    held: each member's inertia is its gear's plus its (rigid) shaft's."""
    ex = MeshExcitation(KBAR, [0.0], [0.0], TORQUE / (N * RS) / KBAR, [0.0], [0.0])
    planets, meshes = jg.planetary_stage(
        "st", sun="sun", ring="ring", carrier="housing", planets=N, teeth_sun=ZS, teeth_planet=ZP,
        teeth_ring=ZR, module_m=MODULE, pressure_angle_rad=ALPHA,
        planet_inertia=INERTIA["planet"][1] + _polar(DIAMETERS["pin"]), half_backlash=(5e-5, 6e-5),
        sun_mesh=ex, ring_mesh=ex)
    bodies = [Body("sun", INERTIA["sun"][1] + _polar(DIAMETERS["sun_shaft"])),
              Body("ring", INERTIA["ring"][1] + _polar(DIAMETERS["ring_shaft"]))]
    return jg.GearTrain(bodies + list(planets), meshes, [], jg.Motor(torque=TORQUE), "sun", "ring")


def test_the_ring_turns_with_its_pinion_and_the_star_turns_back():
    t = star()
    assert t.speed_ratio("pin1") == pytest.approx(-ZS / ZP, rel=1e-15)
    assert t.speed_ratio("ring_shaft") == pytest.approx(-ZS / ZR, rel=1e-15)     # same sense as the planets
    assert t.mesh_orders == pytest.approx([ZS] * (2 * N), rel=1e-12)


def test_stiff_shafts_and_bearings_give_the_rotational_planetary_modes():
    """With shafts and bearings s times stiffer the star stage's four elastic modes (one
    rotational, a planet pair of multiplicity N - 1 and one more) tend to the purely
    rotational model's as 1/s (measured: 1.4e-3 at s = 1e3, 1.4e-4 at 1e4; at 1e5 the
    eigensolver's rounding, 1e-6 in the planet pair's split, takes over). This checks the
    rotations: the speeds, the base radii and the inertias; in this limit the translations
    drop out, so the line of action's direction is the next test's."""
    ref = np.asarray(jg.modes(torsional_star()).frequencies_hz)
    assert ref.size == 4
    err = {}
    for s in (1e3, 1e4):
        md = jg.coupled_modes(star(s))
        f = np.asarray(md.frequencies_hz)[:4]
        assert md.kinds[:4] == ("torsional",) * 4
        err[s] = np.abs(f - ref) / ref
    assert np.all(err[1e4] < 2e-4)
    np.testing.assert_allclose(err[1e3] / err[1e4], 10.0, rtol=0.05)         # the 1/s law


@pytest.mark.parametrize("helix", [0.0, np.deg2rad(20.0)])
def test_a_planet_pin_carries_twice_the_tangential_force_and_no_thrust(helix):
    """Static load of a star stage (textbook equilibrium of a planet): each planet takes the
    transverse force F = T / (N r_bs) from the sun and the same from the ring; the radial
    parts F sin(alpha) cancel and the tangential ones add, so its pin carries 2 F cos(alpha)
    normal to the carrier radius, in the direction the sun's teeth move, and the helical
    thrusts of the two meshes on it cancel; the sun and the ring, held by N equal
    planets, load their bearings with nothing in the plane."""
    psi = np.deg2rad([10.0, 130.0, 250.0])
    s = jg.coupled_static(star(helix=helix, psi=psi))
    f = TORQUE / (N * RS)
    np.testing.assert_allclose(np.asarray(s.mesh_force), f, rtol=1e-9)
    bf = np.asarray(s.bearing_force)
    on = {name: bf[[i for i, b in enumerate(s.bearings) if b.startswith(name)]].sum(axis=0) for name in
          ("sun_shaft", "ring_shaft", "pin1", "pin2", "pin3")}
    for n in range(N):
        radial = np.array([np.cos(psi[n]), np.sin(psi[n])])
        tangential = np.array([-radial[1], radial[0]])          # the sun turns counter-clockwise
        load = on[f"pin{n + 1}"]
        assert load[:2] @ tangential == pytest.approx(2 * f * np.cos(ALPHA), rel=1e-9)
        assert abs(load[:2] @ radial) < 1e-9 * f
        assert abs(load[2]) < 1e-9 * f
    for member in ("sun_shaft", "ring_shaft"):
        assert np.all(np.abs(on[member][:2]) < 1e-9 * f)
    # the thrust: the sun's and the ring's are opposite, each N F tan(beta)
    assert on["sun_shaft"][2] == pytest.approx(-on["ring_shaft"][2], abs=1e-9 * f)
    assert abs(on["sun_shaft"][2]) == pytest.approx(N * f * np.tan(helix), abs=1e-9 * f)


def test_bad_internal_meshes_are_refused_by_name():
    t = star()
    bodies = list(t.bodies)
    def ring(name):
        return [Gear(b.name, b.rotor, b.node, b.mass, b.polar, b.diametral, b.teeth, b.base_radius, True)
                if b.name == name else b for b in bodies]

    with pytest.raises(ParameterError, match=r"mesh\.sp1: the ring 'p1' has 21 teeth, the gear inside it 'sun' 24"):
        CoupledTrain(t.rotors, ring("p1"), t.bearings, t.meshes, t.motor, "sun", "ring")
    with pytest.raises(ParameterError, match=r"mesh\.pr1: both gears \('p1', 'ring'\) are rings"):
        CoupledTrain(t.rotors, ring("p1"), t.bearings, t.meshes[1:2], t.motor, "sun", "ring")
    small = [b if b.name != "ring" else Gear("ring", "ring_shaft", 1, *INERTIA["ring"], 20, RR, True) for b in bodies]
    with pytest.raises(ParameterError, match=r"mesh\.pr1: the ring 'ring' has 20 teeth"):
        CoupledTrain(t.rotors, small, t.bearings, t.meshes, t.motor, "sun", "ring")


def test_the_file_form_carries_the_ring_and_the_mesh_phase():
    """A ring is ``internal = true`` on its [[gear]]; the centre distance of an internal mesh
    is checked against (r_b,ring - r_b,pinion) / cos(alpha_t)."""
    t = star()
    phased = CoupledTrain(t.rotors, t.bodies, t.bearings,
                          [GearMesh(m.name, m.gears, m.excitation, m.half_backlash, m.pressure_angle, phase=0.25 * j)
                           for j, m in enumerate(t.meshes)], t.motor, "sun", "ring")
    text = rotor_to_toml(phased)
    back = parse_config(text)
    assert back.body("ring").internal and not back.body("sun").internal
    assert [float(m.phase) for m in back.meshes] == pytest.approx([0.25 * j for j in range(2 * N)])
    np.testing.assert_allclose(np.asarray(jg.coupled_modes(back).frequencies_hz)[:6],
                               np.asarray(jg.coupled_modes(phased).frequencies_hz)[:6], rtol=1e-12)
    moved = text.replace(f"position_m = [{RC!r}, 0.0]", f"position_m = [{RC * 1.01!r}, 0.0]")
    assert moved != text
    with pytest.raises(ParameterError, match=r"mesh\.sp1: the shafts .* apart"):
        parse_config(moved)
    with pytest.raises(ParameterError, match=r"internal"):
        parse_config(text.replace("internal = true", "internal = 1"))
    with pytest.raises(ParameterError, match=r"mesh\.sp1\.phase"):
        parse_config(text.replace("phase = 0.0", "phase = nan", 1))


def test_an_undamped_train_is_refused_before_a_sweep():
    """With no damping the transients never decay: the sweep says so instead of dividing by
    a zero decay rate."""
    with pytest.raises(ParameterError, match=r"Hz has no damping .* give \[damping\]"):
        jg.sweep_continuation(star(), jg.make_model("nti"), [2000.0, 3000.0])
