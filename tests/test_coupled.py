"""The coupled lateral-torsional-axial model against closed forms (docs/coupled.md):
the Timoshenko element against Friswell's matrices, a rigid disc on a massless shaft on
two bearings (at rest and spinning), the four-degree spur pair on bearings along the line
of action, and the static thrust and tilting moment of a helical pair."""

import numpy as np
import pytest

from jaxgear import ParameterError
from jaxgear.analysis.coupled_modes import coupled_modes
from jaxgear.analysis.coupled_static import coupled_static
from jaxgear.model.coupled import (Bearing, CoupledTrain, Disc, Gear, GearMesh, Material, ShaftLine,
                                   element_matrices, shear_coefficient)
from jaxgear.model.coupled.beam import section
from jaxgear.model.mesh_excitation import MeshExcitation
from jaxgear.model.motor import Motor

STEEL = Material("steel", 7810.0, 211e9, 81.2e9)
#: a shaft that neither bends nor weighs anything next to its discs
RIGID_LIGHT = Material("rigid", 1e-3, 2.11e17, 8.12e16)
LIGHT = Material("light", 1e-3, 211e9, 81.2e9)


def test_the_element_is_friswells_timoshenko_beam():
    """Stiffness, translational and rotary mass of the x-z plane equal the closed forms of
    Friswell et al. (2010) Eqs. (5.94)-(5.99); the y-z plane is the same with the slope
    -tx; G is skew and the matrices symmetric."""
    L, D = 0.05, 0.04
    m, k, g = (np.asarray(a) for a in element_matrices(L, D, 0.0, 7810.0, 211e9, 81.2e9))
    nu = 211e9 / (2 * 81.2e9) - 1
    kap = shear_coefficient(nu)
    assert kap == pytest.approx(6 * (1 + nu) / (7 + 6 * nu), rel=1e-14)      # Cowper, solid
    A, I, _ = (float(v) for v in section(D))
    p = 12 * 211e9 * I / (kap * 81.2e9 * A * L ** 2)
    kf = 211e9 * I / ((1 + p) * L ** 3) * np.array(
        [[12, 6 * L, -12, 6 * L], [6 * L, (4 + p) * L ** 2, -6 * L, (2 - p) * L ** 2],
         [-12, -6 * L, 12, -6 * L], [6 * L, (2 - p) * L ** 2, -6 * L, (4 + p) * L ** 2]])
    m1, m2 = 312 + 588 * p + 280 * p ** 2, (44 + 77 * p + 35 * p ** 2) * L
    m3, m4 = 108 + 252 * p + 140 * p ** 2, -(26 + 63 * p + 35 * p ** 2) * L
    m5, m6 = (8 + 14 * p + 7 * p ** 2) * L ** 2, -(6 + 14 * p + 7 * p ** 2) * L ** 2
    mt = 7810 * A * L / (840 * (1 + p) ** 2) * np.array(
        [[m1, m2, m3, m4], [m2, m5, -m4, m6], [m3, -m4, m1, -m2], [m4, m6, -m2, m5]])
    m8, m9, m10 = (3 - 15 * p) * L, (4 + 5 * p + 10 * p ** 2) * L ** 2, (-1 - 5 * p + 5 * p ** 2) * L ** 2
    mr = 7810 * I / (30 * (1 + p) ** 2 * L) * np.array(
        [[36, m8, -36, m8], [m8, m9, -m8, m10], [-36, -m8, 36, -m8], [m8, m10, -m8, m9]])
    xz = [0, 4, 6, 10]
    yz = [1, 3, 7, 9]
    flip = np.diag([1.0, -1.0, 1.0, -1.0])
    np.testing.assert_allclose(k[np.ix_(xz, xz)], kf, rtol=1e-12, atol=1e-12 * np.abs(kf).max())
    np.testing.assert_allclose(m[np.ix_(xz, xz)], mt + mr, rtol=1e-12, atol=1e-12 * np.abs(mt).max())
    np.testing.assert_allclose(k[np.ix_(yz, yz)], flip @ kf @ flip, rtol=1e-12, atol=1e-12 * np.abs(kf).max())
    # axial bar and torsion: EA/L, GJ/L and the consistent masses rho A L / 6 [2 1; 1 2]
    assert k[2, 2] == pytest.approx(211e9 * A / L, rel=1e-12)
    assert k[5, 11] == pytest.approx(-81.2e9 * 2 * I / L, rel=1e-12)
    assert m[2, 8] == pytest.approx(7810 * A * L / 6, rel=1e-12)
    np.testing.assert_allclose(g, -g.T, atol=0)
    # Friswell's gyroscopic matrix: its (tx, ty) block of the tilts is Ip / I = 2 times the
    # rotary mass of the slopes (the same integral of the slope shape functions)
    np.testing.assert_allclose(g[np.ix_([3, 9], [4, 10])], 2 * mr[np.ix_([1, 3], [1, 3])], rtol=1e-12)


def _motor():
    return Motor(50.0)


def _disc_on_shaft(material, length=0.4, d=0.03, kb=2e7, mass=12.0, ip=0.09, idia=0.05, n_el=2, ktilt=0.0):
    st = np.linspace(0.0, length, n_el + 1)
    shaft = ShaftLine("s", st, np.full(n_el, d), np.zeros(n_el), material, [0.0, 0.0])
    disc = Disc("disc", "s", n_el // 2, mass, ip, idia)
    bearings = [Bearing.from_terms(f"b{i}", "s", n, {"xx": kb, "yy": kb, "tilt": ktilt, "zz": 1e6, "torsion": 1e5})
                for i, n in enumerate((0, n_el))]
    return CoupledTrain([shaft], [disc], bearings, [], _motor(), "disc")


def _modes_by_kind(train, rpm=0.0):
    md = coupled_modes(train, rpm)
    return md, np.asarray(md.frequencies_hz)


def test_a_disc_on_a_massless_shaft_on_two_bearings():
    """Jeffcott: a disc at mid-span of a massless shaft; the lateral frequency from the
    shaft's mid-span stiffness (bending 48 EI / L^3 with the shear term L / (4 kappa G A))
    in series with the two bearings: w^2 = k_eq / m, a pair (x and y)."""
    L, d, kb, mass = 0.4, 0.03, 2e7, 12.0
    t = _disc_on_shaft(LIGHT, L, d, kb, mass)
    A, I, _ = (float(v) for v in section(d))
    kap = shear_coefficient(211e9 / (2 * 81.2e9) - 1)
    shaft = 1.0 / (L ** 3 / (48 * 211e9 * I) + L / (4 * kap * 81.2e9 * A))
    keq = 1.0 / (1.0 / shaft + 1.0 / (2 * kb))
    want = np.sqrt(keq / mass) / (2 * np.pi)
    md, f = _modes_by_kind(t)
    lateral = [fi for fi, k in zip(f, md.kinds) if k == "lateral"]
    assert lateral[0] == pytest.approx(want, rel=1e-6)
    assert lateral[1] == pytest.approx(want, rel=1e-6)


def test_a_rigid_shaft_tilts_on_its_bearings_and_splits_with_speed():
    """A rigid, light shaft: translation w^2 = 2 k_b / m; tilt k_t = 2 k_b (L/2)^2 against
    Id at rest, and at spin Omega the gyroscopic pair
    w = (+-Ip Omega + sqrt((Ip Omega)^2 + 4 Id k_t)) / (2 Id), forward above backward."""
    L, kb, mass, ip, idia = 0.4, 2e7, 12.0, 0.09, 0.05
    t = _disc_on_shaft(RIGID_LIGHT, L, 0.03, kb, mass, ip, idia)
    md, f = _modes_by_kind(t)
    # the "rigid" shaft is 1.6e5 times stiffer than the bearings in bending: the series
    # formula keeps the translation exact; the tilt carries an error of that order
    A, I, _ = (float(v) for v in section(0.03))
    kap = shear_coefficient(2.11e17 / (2 * 8.12e16) - 1)
    shaft = 1.0 / (L ** 3 / (48 * 2.11e17 * I) + L / (4 * kap * 8.12e16 * A))
    trans = np.sqrt(1.0 / (1.0 / shaft + 1.0 / (2 * kb)) / mass) / (2 * np.pi)
    kt = 2 * kb * (L / 2) ** 2
    tilt = np.sqrt(kt / idia) / (2 * np.pi)
    lat = sorted(fi for fi, k in zip(f, md.kinds) if k == "lateral")[:2]
    tl = sorted(fi for fi, k in zip(f, md.kinds) if k == "tilt")[:2]
    np.testing.assert_allclose(lat, [trans, trans], rtol=1e-7)
    np.testing.assert_allclose(tl, [tilt, tilt], rtol=2e-5)
    rpm = 6000.0
    om = rpm * 2 * np.pi / 60
    md, f = _modes_by_kind(t, rpm)
    fw = (ip * om + np.sqrt((ip * om) ** 2 + 4 * idia * kt)) / (2 * idia) / (2 * np.pi)
    bw = (-ip * om + np.sqrt((ip * om) ** 2 + 4 * idia * kt)) / (2 * idia) / (2 * np.pi)
    got = {}
    for fi, k, w in zip(f, md.kinds, md.whirl):
        if k == "tilt":
            got.setdefault(w, fi)                      # the lowest of each whirl
    assert got["forward"] == pytest.approx(fw, rel=2e-5)
    assert got["backward"] == pytest.approx(bw, rel=2e-5)
    assert fw / bw > 1.2                              # the split is no rounding effect
    # the translation does not feel the spin
    lat = sorted(fi for fi, k in zip(f, md.kinds) if k == "lateral")[:2]
    np.testing.assert_allclose(lat, [trans, trans], rtol=1e-7)


def _pair(position_angle=0.0, helix=0.0, hand="right", kb=3e8, kz=0.0, torque=50.0, kbar=4e8,
          material=RIGID_LIGHT):
    """Two shafts (default rigid and light), a gear at mid-span of each, bearings at both ends."""
    alpha = np.deg2rad(20.0)
    r1, r2 = 0.002 * 25 * np.cos(alpha) / 2, 0.002 * 73 * np.cos(alpha) / 2
    c = (r1 + r2) / np.cos(alpha)
    pos2 = [c * np.cos(position_angle), c * np.sin(position_angle)]
    st = np.array([0.0, 0.05, 0.1])
    shafts = [ShaftLine("s1", st, [0.04, 0.04], [0.0, 0.0], material, [0.0, 0.0]),
              ShaftLine("s2", st, [0.04, 0.04], [0.0, 0.0], material, pos2)]
    gears = [Gear("pinion", "s1", 1, 0.5, 2e-4, 1.2e-4, 25, r1), Gear("wheel", "s2", 1, 2.4, 6.9e-3, 3.5e-3, 73, r2)]
    bearings = [Bearing.from_terms(f"{s}{n}", s, n, {"xx": kb, "yy": kb, "zz": kz if n == 0 else 0.0})
                for s in ("s1", "s2") for n in (0, 2)]
    load = torque / r1
    ex = MeshExcitation(kbar, [0.0], [0.0], load / kbar, [0.0], [0.0], name="mesh.m")
    mesh = GearMesh("m", ("pinion", "wheel"), ex, 5e-5, alpha, helix, hand)
    return CoupledTrain(shafts, gears, bearings, [mesh], Motor(torque), "pinion", "wheel"), (r1, r2)


@pytest.mark.parametrize("angle", [0.0, 0.7])
def test_the_spur_pair_on_bearings_is_the_four_degree_model_along_the_line_of_action(angle):
    """Kahraman's four-degree model: translations y_i along the line of action on bearings
    2 k_b, rotations, deflection p = y1 - y2 + r1 th1 + r2 th2; assembled here by hand, its
    three non-zero frequencies are among the coupled model's, whatever the position angle,
    and the rest are the bearings alone (w^2 = 2 k_b / m, motions normal to the line)."""
    kb, kbar = 3e8, 4e8
    t, (r1, r2) = _pair(angle, kb=kb, kbar=kbar)
    m1, m2, i1, i2 = 0.5, 2.4, 2e-4, 6.9e-3
    mm = np.diag([m1, m2, i1, i2])
    v = np.array([1.0, -1.0, r1, r2])
    kk = np.diag([2 * kb, 2 * kb, 0.0, 0.0]) + kbar * np.outer(v, v)
    w2 = np.linalg.eigvals(np.linalg.solve(mm, kk)).real
    four = np.sort(np.sqrt(w2[w2 > 1.0])) / (2 * np.pi)
    md = coupled_modes(t)
    f = np.asarray(md.frequencies_hz)
    normal = np.sqrt(2 * kb / np.array([m1, m2])) / (2 * np.pi)
    for want in list(four) + list(normal):
        assert np.min(np.abs(f - want) / want) < 1e-6, (want, f[:12])


@pytest.mark.parametrize("hand", ["right", "left"])
def test_a_helical_pair_thrusts_its_bearings_by_the_transverse_force_times_tan_beta(hand):
    """Static load: the transverse mesh force F = T / r_b1, the axial bearing loads F tan(beta_b)
    (opposite on the two shafts; its sign set by the hand), and the tilting moment of the
    thrust at the base radius, F tan(beta_b) r_b, carried by the radial bearing forces as a
    couple over the bearing span. Equilibrium alone sets these, so the shafts are steel."""
    beta = np.deg2rad(22.0)
    torque = 50.0
    t, (r1, r2) = _pair(0.3, helix=beta, hand=hand, kz=5e8, torque=torque, material=STEEL)
    s = coupled_static(t)
    f_t = torque / r1
    assert float(s.mesh_force[0]) == pytest.approx(f_t, rel=1e-9)
    bf = np.asarray(s.bearing_force)
    names = s.bearings
    axial = {sh: sum(bf[i, 2] for i, n in enumerate(names) if n.startswith(sh)) for sh in ("s1", "s2")}
    assert abs(axial["s1"]) == pytest.approx(f_t * np.tan(beta), rel=1e-9)
    assert axial["s2"] == pytest.approx(-axial["s1"], rel=1e-9)
    # right-hand driver turning counter-clockwise pushes the driven gear to -z (docs/coupled.md)
    assert np.sign(axial["s2"]) == (-1 if hand == "right" else 1)
    for sh, rb in (("s1", r1), ("s2", r2)):
        idx = [i for i, n in enumerate(names) if n.startswith(sh)]
        zb = np.array([0.0, 0.1]) - 0.05          # bearing positions about the gear
        # moment about the gear centre of the bearings' loads on the shaft (-bf): r x F
        mx = sum(zb[j] * bf[i, 1] for j, i in enumerate(idx))
        my = -sum(zb[j] * bf[i, 0] for j, i in enumerate(idx))
        assert np.hypot(mx, my) == pytest.approx(f_t * np.tan(beta) * rb, rel=1e-9)
        # the radial loads balance the transverse mesh force
        assert np.hypot(bf[idx, 0].sum(), bf[idx, 1].sum()) == pytest.approx(f_t, rel=1e-9)


def test_bad_geometry_is_refused_with_the_element_named():
    st = np.linspace(0, 0.2, 3)
    s = ShaftLine("s", st, [0.04, 0.04], [0.0, 0.0], STEEL, [0.0, 0.0])
    ok = Bearing.from_terms("b", "s", 0, {"xx": 1e8, "yy": 1e8})
    with pytest.raises(ParameterError, match=r"bearing\.far\.node = 7: shaft 's' has nodes 0 to 2"):
        CoupledTrain([s], [Disc("d", "s", 1, 1.0, 0.01, 0.01)],
                     [ok, Bearing.from_terms("far", "s", 7, {"xx": 1e8})], [], _motor(), "d")
    with pytest.raises(ParameterError, match=r"disc\.d\.node = 3"):
        CoupledTrain([s], [Disc("d", "s", 3, 1.0, 0.01, 0.01)], [ok], [], _motor(), "d")
    with pytest.raises(ParameterError, match=r"rotor\.s has no bearing"):
        CoupledTrain([s], [Disc("d", "s", 1, 1.0, 0.01, 0.01)], [], [], _motor(), "d")
    with pytest.raises(ParameterError, match=r"rotor\.s\.stations .*ascend"):
        ShaftLine("s", [0.0, 0.1, 0.1], [0.04, 0.04], [0.0, 0.0], STEEL, [0.0, 0.0])
    with pytest.raises(ParameterError, match=r"rotor\.s\.inner_diameter\[1\]"):
        ShaftLine("s", st, [0.04, 0.04], [0.0, 0.05], STEEL, [0.0, 0.0])
    with pytest.raises(ParameterError, match=r"material\.m: .*Poisson"):
        Material("m", 7800.0, 200e9, 50e9)
    with pytest.raises(ParameterError, match=r"bearing\.z\.stiffness is zero"):
        Bearing.from_terms("z", "s", 0, {})
    with pytest.raises(ParameterError, match=r"unknown term bearing\.q\.stiffness\.kx"):
        Bearing.from_terms("q", "s", 0, {"kx": 1.0})


def test_the_driver_comes_first_and_speeds_follow_the_teeth():
    t, _ = _pair()
    assert t.speed_ratio("s2") == pytest.approx(-25 / 73, rel=1e-15)
    m = t.meshes[0]
    flipped = GearMesh("m", ("wheel", "pinion"), m.excitation, m.half_backlash, m.pressure_angle)
    with pytest.raises(ParameterError, match=r"mesh\.m\.gears .*first gear must be the driver"):
        CoupledTrain(t.rotors, t.bodies, t.bearings, [flipped], t.motor, "pinion", "wheel")


def test_the_coupled_file_reads_writes_and_reads_back_to_the_same_train(capsys):
    """two-shaft-rotor.toml -> CoupledTrain -> `jaxgear config --config` text -> the same
    matrices; a typo and a gear off its shaft are refused with the key or element named."""
    from jaxgear.cli.app import main
    from jaxgear.examples import example_toml, example_train
    from jaxgear.io.config_files import parse_config

    t = example_train("two-shaft-rotor")
    path = __import__("pathlib").Path(__file__).resolve().parent.parent / "jaxgear" / "examples" / "two-shaft-rotor.toml"
    assert main(["config", "--config", str(path)]) == 0
    back = parse_config(capsys.readouterr().out)
    for a, b in zip(t.matrices(), back.matrices()):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    text = example_toml("two-shaft-rotor")
    with pytest.raises(ParameterError, match=r"unknown key bearing\.pinion_a\.kxy_ in .*did you mean"):
        parse_config(text.replace("kxx = 1.0e8                  # N/m", "kxy_ = 1.0e8"))
    with pytest.raises(ParameterError, match=r"gear\.wheel\.node = 9: shaft 'wheel_shaft' has nodes 0 to 4"):
        parse_config(text.replace('rotor = "wheel_shaft"\nnode = 2', 'rotor = "wheel_shaft"\nnode = 9'))
    with pytest.raises(ParameterError, match=r"mesh\.m: the shafts .* are 0\.1 m apart"):
        parse_config(text.replace("position_m = [0.098, 0.0]", "position_m = [0.1, 0.0]"))
    with pytest.raises(ParameterError, match=r"rotor\.wheel_shaft has no bearing"):
        parse_config(text.replace('rotor = "wheel_shaft"\nnode = 0', 'rotor = "pinion_shaft"\nnode = 1')
                     .replace('rotor = "wheel_shaft"\nnode = 4', 'rotor = "pinion_shaft"\nnode = 3'))
