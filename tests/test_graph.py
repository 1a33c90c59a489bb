"""Gear trains as graphs: a single mesh and a planetary stage against closed forms and an
independent assembly of Lin & Parker's (1999) purely rotational model; bad graphs.

Every test compares with something computed here without jaxgear's machinery: closed
forms (one-degree-of-freedom oscillator, backlash oscillator period, the planet-mode
frequency) or numpy/scipy on matrices written from the paper's formulas.
"""

import math

import numpy as np
import pytest
import scipy.linalg

import jaxgear as jg
from jaxgear.model.graph import GROUND, Body, GearTrain, Mesh, Shaft
from jaxgear.model.planetary import planetary_stage

DEG20 = math.radians(20.0)


def _excitation(kbar, dbar, delta=(), psi=None, load=None, name="mesh"):
    delta = np.asarray(delta, float)
    psi = np.zeros_like(delta) if psi is None else np.asarray(psi, float)
    return jg.MeshExcitation(kbar, np.zeros(delta.shape[0]), np.zeros(delta.shape[0]), dbar, delta, psi,
                             load=load, name=name)


# ---- a single mesh: pinion and wheel with a balanced load ---------------------------------
Z1, Z2, MODULE = 20, 50, 3e-3
R1 = MODULE * Z1 * math.cos(DEG20) / 2
R2 = MODULE * Z2 * math.cos(DEG20) / 2
I1, I2 = 2e-3, 3e-2
KBAR = 2e8
INV_ME = R1 ** 2 / I1 + R2 ** 2 / I2          # 1 / m_e of the mesh coordinate


def _pair(excitation, *, torque=100.0, alpha=0.0, beta=0.0, b=50e-6):
    bodies = (Body("pinion", I1), Body("wheel", I2))
    mesh = Mesh("m", ("pinion", "wheel"), (Z1, Z2), np.array([R1, R2]), b, excitation)
    return GearTrain(bodies, (mesh,), (), jg.Motor(torque, ripple=0.0), "pinion", "wheel",
                     alpha=alpha, beta=beta, name="pair")


def test_pair_gear_mode_closed_form():
    train = _pair(_excitation(KBAR, 10e-6))
    f = np.asarray(jg.modes(train, 2).frequencies_hz)
    assert f.shape == (1,)
    np.testing.assert_allclose(f[0], math.sqrt(KBAR * INV_ME) / (2 * math.pi), rtol=1e-12)


def test_pair_static_te_response_one_dof_closed_form():
    """NTI response to delta_1 against m_e q'' + (alpha m_e + c) q' + k q = k s + c s',
    s = delta cos(w t + psi), 1/m_e = r1^2/I1 + r2^2/I2, c = beta kbar.

    (The mesh force F = k (q - e) + c (q' - e') with e = q_s - Fbar/k acts on the mesh
    coordinate with the inverse mass 1/m_e; the mean parts balance the load.) The steady
    amplitude is Q = delta e^{j psi} (k + j w c) / (k - m_e w^2 + j w (alpha m_e + c)) and
    the rms of the deflection |Q| / sqrt(2).
    """
    alpha, beta = 30.0, 2e-6
    delta, psi = 0.7e-6, 0.4
    train = _pair(_excitation(KBAR, 10e-6, [delta], [psi]), alpha=alpha, beta=beta)
    rpm = 4000.0
    w = Z1 * rpm * 2 * math.pi / 60        # mesh order Z1 per pinion revolution
    me, c = 1.0 / INV_ME, beta * KBAR
    q_hat = delta * np.exp(1j * psi) * (KBAR + 1j * w * c) / (KBAR - me * w ** 2 + 1j * w * (alpha * me + c))
    resp = jg.linear_response(train, rpm, 2)
    src = np.asarray(resp.sources)
    # the mesh's harmonics at w: delta_1 and the (zero) unloaded-TE harmonic upsilon_1
    rows = np.flatnonzero((src == 1) & np.isclose(np.asarray(resp.frequencies), w, rtol=1e-14))
    assert rows.size == 2
    np.testing.assert_allclose(complex(np.asarray(resp.amplitudes)[rows, 0].sum()), q_hat, rtol=1e-10)
    np.testing.assert_allclose(float(resp.rms()[0]), abs(q_hat) / math.sqrt(2), rtol=1e-10)


def test_pair_free_oscillation_through_backlash_period():
    """Undamped free vibration through the backlash: T = (2 pi / wn) (1 + 2 b / (pi (A - b))).

    In contact (|s| > b) the relative deflection s = q - e oscillates harmonically at wn
    about +-b with amplitude A - b, half a period 2 pi / wn per two contacts; it crosses
    the 2 b gap at the contact speed wn (A - b), twice a period: 4 b / (wn (A - b)).

    Centring the spring: the force law acts on s = q - e with e = q_s - L / kbar (NTI,
    Eq. 7), L = MeshExcitation.load. With load = kbar dbar, e = 0 exactly, so the dead
    zone is centred at q = 0. The mean motor torque (it may not be zero) is 1e-9 N m:
    the mean mesh force T / r1 ~ 4e-8 N shifts the centre by Fbar / kbar ~ 2e-16 m,
    1e-11 of the amplitude, and adds no drift (it is balanced by the load). No damping
    (alpha = beta = 0), no ripple, no excitation harmonics. Start at q = A at rest.
    """
    b, amp, dbar = 10e-6, 30e-6, 10e-6
    ex = _excitation(KBAR, dbar, load=KBAR * dbar)
    train = _pair(ex, torque=1e-9, b=b)
    model = jg.make_model("nti", "exact")
    wn = math.sqrt(KBAR * INV_ME)
    t_expected = 2 * math.pi / wn * (1 + 2 * b / (math.pi * (amp - b)))
    h = jg.simulate(train, model, 1000.0, 10.5 * t_expected, y0=np.array([amp, 0.0]),
                    sample_rate_hz=200.0 / t_expected)
    t, q = np.asarray(h.t), np.asarray(h.q[:, 0])
    # the oscillation is symmetric about the centre: it reaches -A
    assert q.min() == pytest.approx(-amp, rel=1e-4)
    # downward zero crossings, linearly interpolated (q is linear in t inside the gap)
    i = np.flatnonzero((q[:-1] > 0) & (q[1:] <= 0))
    tc = t[i] + q[i] / (q[i] - q[i + 1]) * (t[i + 1] - t[i])
    assert tc.size >= 10
    period = (tc[-1] - tc[0]) / (tc.size - 1)
    np.testing.assert_allclose(period, t_expected, rtol=5e-3)
    # much better than the 0.5% asked for; and far from the linear period
    np.testing.assert_allclose(period, t_expected, rtol=1e-5)
    assert period > 1.3 * 2 * math.pi / wn


# ---- a planetary stage: sun input, ring held, carrier to ground -----------------------------
ZS, ZP, ZR = 25, 23, 71           # (Zs + Zr) = 96: assembles with N = 3 and N = 4 equally spaced
PM = 2e-3                         # module (m)
RS = PM * ZS * math.cos(DEG20) / 2
RP = PM * ZP * math.cos(DEG20) / 2
RR = PM * ZR * math.cos(DEG20) / 2
RC = PM * (ZS + ZP) / 2
I_SUN, I_CAR, I_PL, M_PL = 2e-3, 5e-2, 1e-4, 0.5
K_SP, K_RP, K_OUT = 3e8, 4e8, 1e5
BETA = 1e-6
# static-TE harmonics l = 1..4 of every sun-planet and ring-planet mesh
D_SUN = [1.0e-6, 0.5e-6, 0.3e-6, 0.2e-6]
D_RING = [0.8e-6, 0.4e-6, 0.25e-6, 0.15e-6]


def _planetary(n, *, planet_mass=M_PL, **kw):
    sun_ex = _excitation(K_SP, 10e-6, D_SUN, [0.1, 0.2, 0.3, 0.4], name="sun mesh")
    ring_ex = _excitation(K_RP, 8e-6, D_RING, [0.5, 0.6, 0.7, 0.8], name="ring mesh")
    args = dict(sun="sun", ring=GROUND, carrier="carrier", planets=n, teeth_sun=ZS, teeth_planet=ZP,
                teeth_ring=ZR, module_m=PM, pressure_angle_rad=DEG20, planet_inertia=I_PL,
                planet_mass=planet_mass, half_backlash=(50e-6, 60e-6), sun_mesh=sun_ex, ring_mesh=ring_ex)
    args.update(kw)
    planets, meshes = planetary_stage("st", **args)
    bodies = (Body("sun", I_SUN), Body("carrier", I_CAR)) + planets
    shafts = (Shaft("output", ("carrier", GROUND), K_OUT),)
    return GearTrain(bodies, meshes, shafts, jg.Motor(200.0, ripple=0.0), "sun", None, beta=BETA,
                     name=f"planetary N={n}")


def _lin_parker(n, planet_mass=M_PL):
    """Lin & Parker (1999) purely rotational model, ring held, carrier on a torsional spring.

    Coordinates u = (u_c, u_s, u_1..u_N) with u_j = r_j theta_j (r_c for the carrier,
    base radii for sun and planets). Mesh deflections delta_sn = u_s + u_n - u_c cos(alpha),
    delta_rn = u_r - u_n - u_c cos(alpha) with u_r = 0; potential energy
    1/2 sum (k_sp delta_sn^2 + k_rp delta_rn^2) + 1/2 k_out theta_c^2; mass matrix
    diag(I_c / r_c^2 + N m_p, I_s / r_s^2, I_p / r_p^2, ...).
    Returns (K, M, S) with S the diagonal map to body rotations, theta = S u.
    """
    dim = 2 + n
    ca = math.cos(DEG20)
    k = np.zeros((dim, dim))
    for p in range(n):
        d_s = np.zeros(dim)
        d_s[0], d_s[1], d_s[2 + p] = -ca, 1.0, 1.0
        d_r = np.zeros(dim)
        d_r[0], d_r[2 + p] = -ca, -1.0
        k += K_SP * np.outer(d_s, d_s) + K_RP * np.outer(d_r, d_r)
    k[0, 0] += K_OUT / RC ** 2
    m = np.diag([I_CAR / RC ** 2 + n * planet_mass, I_SUN / RS ** 2] + [I_PL / RP ** 2] * n)
    to_theta = np.diag([1 / RC, 1 / RS] + [1 / RP] * n)   # theta = S u (body order carrier, sun, planets)
    return k, m, to_theta


@pytest.mark.parametrize("n", [3, 4])
def test_planetary_frequencies_against_lin_parker(n):
    train = _planetary(n)
    f = np.asarray(jg.modes(train, 3).frequencies_hz)
    k, m, _ = _lin_parker(n)
    w2 = scipy.linalg.eigh(k, m, eigvals_only=True)
    f_ref = np.sqrt(w2) / (2 * math.pi)
    assert f.shape == (n + 2,)
    np.testing.assert_allclose(f, f_ref, rtol=1e-9)


@pytest.mark.parametrize("n", [3, 4])
def test_planetary_drive_mode_against_lin_parker(n):
    """Drive-mode model (balanced load on the carrier, no shaft): the elastic modes of
    the free Lin & Parker stage (k_out = 0), whose rigid rotation (w = 0) it drops."""
    full = _planetary(n)
    train = GearTrain(full.bodies, full.meshes, (), full.motor, "sun", "carrier", beta=BETA)
    f = np.asarray(jg.modes(train, 2).frequencies_hz)
    k, m, _ = _lin_parker(n)
    k[0, 0] -= K_OUT / RC ** 2
    w2 = scipy.linalg.eigh(k, m, eigvals_only=True)
    assert abs(w2[0]) < 1e-9 * w2[1]
    np.testing.assert_allclose(f, np.sqrt(w2[1:]) / (2 * math.pi), rtol=1e-9)


@pytest.mark.parametrize("n", [3, 4])
def test_planetary_planet_modes(n):
    """N - 1 repeated planet modes at w^2 = (k_sp + k_rp) r_p^2 / I_p in which sun and
    carrier do not turn (Lin & Parker 1999); the other modes turn them."""
    train = _planetary(n)
    md = jg.modes(train, 3)
    f = np.asarray(md.frequencies_hz)
    shapes = np.asarray(md.body_shapes)
    names = train.body_names
    f_planet = math.sqrt((K_SP + K_RP) * RP ** 2 / I_PL) / (2 * math.pi)
    planet = np.flatnonzero(np.isclose(f, f_planet, rtol=1e-9))
    assert planet.size == n - 1, (f, f_planet)
    np.testing.assert_allclose(f[planet], f[planet[0]], rtol=1e-12)
    for i in planet:
        col = shapes[:, i]
        big = np.max(np.abs(col))
        assert abs(col[names.index("sun")]) <= 1e-8 * big
        assert abs(col[names.index("carrier")]) <= 1e-8 * big
        pl = col[[names.index(f"st.p{p + 1}") for p in range(n)]]
        assert abs(pl.sum()) <= 1e-8 * big          # planets move with zero net rotation
    for i in np.setdiff1d(np.arange(f.size), planet):
        col = shapes[:, i]
        assert max(abs(col[names.index("sun")]), abs(col[names.index("carrier")])) > 1e-3


@pytest.mark.parametrize("n", [3, 4])
def test_planetary_mesh_phasing_rule(n):
    """Parker & Lin (2004): with N equally spaced planets, harmonic l of the sun-planet
    (ring-planet) meshes drives the sun and carrier only when l Zs / N (l Zr / N) is an
    integer; otherwise only the planet modes (net planet motion zero); when it is an
    integer, every planet moves alike. Also the complex body response against the
    Lin & Parker matrices with the Parker & Lin phases, solved here with numpy.
    """
    train = _planetary(n)
    rpm = 3000.0
    resp = jg.linear_response(train, rpm, 3)
    w1 = rpm * 2 * math.pi / 60
    names = train.body_names
    r = np.asarray(train.rows(True))                     # [q; twist] = R phi, full column rank
    assert np.linalg.matrix_rank(r) == len(names)
    src = np.asarray(resp.sources)
    freqs = np.asarray(resp.frequencies)
    amps = np.asarray(resp.amplitudes)
    orders = train.mesh_orders
    i_s, i_c = names.index("sun"), names.index("carrier")
    i_p = [names.index(f"st.p{p + 1}") for p in range(n)]

    # independent forced response: M u'' + C u' + K u = sum_j d_j (k_j + i w c_j) e_j
    k_lp, m_lp, to_theta = _lin_parker(n)
    ca = math.cos(DEG20)
    assert all(s == 1.0 for s in train.structure.orientation)   # L&P meshes carry positive load
    for kind, z, teeth, delta, psi0, kj in (("sp", ZS, ZS, D_SUN, [0.1, 0.2, 0.3, 0.4], K_SP),
                                            ("rp", ZR, ZR, D_RING, [0.5, 0.6, 0.7, 0.8], K_RP)):
        meshes = [j for j, nm in enumerate(train.mesh_names) if nm.startswith(f"st.{kind}")]
        assert len(meshes) == n
        for l in range(1, 5):
            phi = np.zeros(len(names), complex)
            for j in meshes:
                wm = orders[j] * w1
                # delta_l and the (zero) unloaded-TE harmonic upsilon_l of mesh j
                rows = np.flatnonzero((src == j + 1) & np.isclose(freqs, l * wm, rtol=1e-12))
                assert rows.size == 2
                phi += np.linalg.lstsq(r, amps[rows].sum(axis=0), rcond=None)[0]
            big = np.max(np.abs(phi[i_p]))
            assert big > 0
            if (l * teeth) % n:
                assert abs(phi[i_s]) <= 1e-9 * big, (kind, l)
                assert abs(phi[i_c]) <= 1e-9 * big, (kind, l)
                assert abs(phi[i_p].sum()) <= 1e-9 * big
            else:
                assert abs(phi[i_s]) > 1e-3 * big and abs(phi[i_c]) > 1e-3 * big, (kind, l)
                np.testing.assert_allclose(phi[i_p], phi[i_p[0]], rtol=1e-9)

            # the same harmonic from the Lin & Parker matrices and Parker & Lin phases
            w = l * orders[meshes[0]] * w1
            f = np.zeros(2 + n, complex)
            for p in range(n):
                gamma = (z * p / n) % 1.0 if kind == "sp" else (-z * p / n) % 1.0
                e = delta[l - 1] * np.exp(1j * (psi0[l - 1] - 2 * math.pi * l * gamma))
                d = np.zeros(2 + n)
                if kind == "sp":
                    d[0], d[1], d[2 + p] = -ca, 1.0, 1.0
                else:
                    d[0], d[2 + p] = -ca, -1.0
                f += d * kj * (1 + 1j * w * BETA) * e
            u = np.linalg.solve(-w ** 2 * m_lp + 1j * w * BETA * k_lp + k_lp, f)
            theta = to_theta @ u                       # carrier, sun, planets
            want = np.zeros(len(names), complex)
            want[i_c], want[i_s] = theta[0], theta[1]
            want[i_p] = theta[2:]
            np.testing.assert_allclose(phi, want, rtol=1e-8, atol=1e-9 * np.max(np.abs(want)))


def test_planet_mass_adds_to_carrier_inertia():
    n = 4
    with_mass = _planetary(n, planet_mass=M_PL)
    without = _planetary(n, planet_mass=0.0)
    j = np.asarray(with_mass.inertias())
    names = with_mass.body_names
    assert j[names.index("carrier")] == pytest.approx(I_CAR + n * M_PL * RC ** 2, rel=1e-13)
    assert j[names.index("sun")] == pytest.approx(I_SUN, rel=1e-15)
    for p in range(n):
        assert j[names.index(f"st.p{p + 1}")] == pytest.approx(I_PL, rel=1e-15)
    assert np.asarray(without.inertias())[names.index("carrier")] == pytest.approx(I_CAR, rel=1e-15)


def test_planetary_geometry_and_phases():
    planets, meshes = planetary_stage(
        "st", sun="sun", ring=GROUND, carrier="carrier", planets=4, teeth_sun=ZS, teeth_planet=ZP,
        teeth_ring=ZR, module_m=PM, pressure_angle_rad=DEG20, planet_inertia=I_PL,
        half_backlash=(50e-6, 60e-6), sun_mesh=_excitation(K_SP, 1e-5), ring_mesh=_excitation(K_RP, 1e-5),
        ring_phase=0.3)
    assert [b.name for b in planets] == ["st.p1", "st.p2", "st.p3", "st.p4"]
    assert [m.name for m in meshes] == ["st.sp1", "st.rp1", "st.sp2", "st.rp2", "st.sp3", "st.rp3",
                                        "st.sp4", "st.rp4"]
    sp, rp = meshes[0::2], meshes[1::2]
    assert all(m.bodies[0] == "sun" and not m.internal and m.carrier == "carrier" for m in sp)
    assert all(m.bodies[0] == GROUND and m.internal and m.carrier == "carrier" for m in rp)
    np.testing.assert_allclose(np.asarray(sp[0].base_radius), [RS, RP], rtol=1e-15)
    np.testing.assert_allclose(np.asarray(rp[0].base_radius), [RR, RP], rtol=1e-15)
    assert float(sp[0].carrier_radius) == pytest.approx(RC, rel=1e-15)
    # gamma_sn = frac(25 (n-1) / 4), gamma_rn = frac(-71 (n-1) / 4) + 0.3
    np.testing.assert_allclose([float(m.phase) for m in sp], [0.0, 0.25, 0.5, 0.75], atol=1e-15)
    np.testing.assert_allclose([float(m.phase) for m in rp], [0.3, 0.55, 0.8, 1.05], atol=1e-15)
    # given (unequal) angles
    psi = [0.0, 2.0, 4.1]
    _, m3 = planetary_stage(
        "u", sun="sun", ring=GROUND, carrier="carrier", planets=3, teeth_sun=ZS, teeth_planet=ZP,
        teeth_ring=ZR, module_m=PM, pressure_angle_rad=DEG20, planet_inertia=I_PL,
        half_backlash=(50e-6, 60e-6), sun_mesh=_excitation(K_SP, 1e-5), ring_mesh=_excitation(K_RP, 1e-5),
        position_angles_rad=psi)
    want_s = [(ZS * x / (2 * math.pi)) % 1 for x in psi]
    want_r = [(-ZR * x / (2 * math.pi)) % 1 for x in psi]
    np.testing.assert_allclose([float(m.phase) for m in m3[0::2]], want_s, atol=1e-12)
    np.testing.assert_allclose([float(m.phase) for m in m3[1::2]], want_r, atol=1e-12)


# ---- bad graphs -----------------------------------------------------------------------------
def _ex():
    return _excitation(KBAR, 1e-5)


def _mesh(name, a, b, za=20, zb=40):
    return Mesh(name, (a, b), (za, zb), np.array([0.02 * za / 20, 0.02 * zb / 20]), 50e-6, _ex())


def test_mesh_with_unknown_body():
    with pytest.raises(jg.ParameterError, match=r"mesh\.m: unknown body 'nope'"):
        GearTrain((Body("a", 1e-3), Body("b", 1e-3)), (_mesh("m", "a", "nope"),), (),
                  jg.Motor(10.0), "a", "b")


def test_body_connected_to_nothing():
    with pytest.raises(jg.ParameterError, match=r"body\.idle: connected to nothing"):
        GearTrain((Body("a", 1e-3), Body("b", 1e-3), Body("idle", 1e-3)), (_mesh("m", "a", "b"),), (),
                  jg.Motor(10.0), "a", "b")


def test_motor_on_no_body():
    with pytest.raises(jg.ParameterError, match=r"motor\.body = 'nope': not a body"):
        GearTrain((Body("a", 1e-3), Body("b", 1e-3)), (_mesh("m", "a", "b"),), (),
                  jg.Motor(10.0), "nope", "b")


def test_over_constrained_loop_cannot_turn():
    """A compound body b (40 teeth to a, 25 to c) and a direct mesh a-c: the loop
    a -> b -> c gives phi_c = phi_a / 4, the mesh a-c phi_c = 0.4 phi_a."""
    bodies = (Body("a", 1e-3), Body("b", 1e-3), Body("c", 1e-3))
    meshes = (_mesh("ab", "a", "b", 20, 40), _mesh("bc", "b", "c", 25, 50), _mesh("ac", "a", "c", 20, 50))
    with pytest.raises(jg.ParameterError, match="cannot turn"):
        GearTrain(bodies, meshes, (), jg.Motor(10.0), "a", "c")


def _stage(**kw):
    args = dict(sun="sun", ring=GROUND, carrier="carrier", planets=3, teeth_sun=ZS, teeth_planet=ZP,
                teeth_ring=ZR, module_m=PM, pressure_angle_rad=DEG20, planet_inertia=I_PL,
                half_backlash=(50e-6, 60e-6), sun_mesh=_ex(), ring_mesh=_ex())
    args.update(kw)
    return planetary_stage("stage1", **args)


def test_planetary_inconsistent_tooth_counts():
    with pytest.raises(jg.ParameterError, match=r"'stage1'.*inconsistent tooth counts.*72.*71"):
        _stage(teeth_ring=72)


def test_planetary_bad_planet_counts_and_layouts():
    with pytest.raises(jg.ParameterError, match=r"'stage1'.*planets = 0"):
        _stage(planets=0)
    with pytest.raises(jg.ParameterError, match=r"'stage1'.*5 equally spaced planets cannot be assembled"):
        _stage(planets=5)
    # six planets assemble (96 / 6 = 16) but their tips overlap: 2 r_c sin(30 deg) = 24 m < 25 m
    with pytest.raises(jg.ParameterError, match=r"'stage1'.*planets would overlap"):
        _stage(planets=6)
    with pytest.raises(jg.ParameterError, match=r"'stage1'.*planets would overlap"):
        _stage(planets=2, position_angles_rad=[0.0, 0.3])
    _stage(planets=5, position_angles_rad=[0.0, 1.2, 2.5, 3.8, 5.0])   # given angles: no assembly check
    with pytest.raises(jg.ParameterError, match=r"'stage1'.*position_angles_rad has 2 values for 3"):
        _stage(position_angles_rad=[0.0, 2.0])
    with pytest.raises(jg.ParameterError, match=r"'stage1'.*own body"):
        _stage(ring="sun")


@pytest.mark.parametrize("inertia", [0.0, -1e-3])
def test_zero_or_negative_inertia(inertia):
    with pytest.raises(jg.ParameterError, match=r"body\.a\.inertia = .*must be finite and positive"):
        Body("a", inertia)
    with pytest.raises(jg.ParameterError, match=r"'stage1'.*planet_inertia"):
        _stage(planet_inertia=inertia)


def test_zero_stiffness():
    with pytest.raises(jg.ParameterError, match=r"soft\.kbar = 0\.0 N/m: must be finite and positive"):
        _excitation(0.0, 1e-5, name="soft")
    with pytest.raises(jg.ParameterError, match=r"shaft\.out\.stiffness = 0\.0 N m/rad"):
        Shaft("out", ("carrier", GROUND), 0.0)


def test_ltca_per_mesh_on_a_graph_uses_each_mesh_geometry_and_static_load():
    """with_ltca_excitations on a GearTrain: each mesh from its own GearPair at the mesh load
    of the graph's statics (T/r1 for a single pair), equal to the contact model run directly."""
    from jaxgear.contact.ltca import Modifications, ltca_excitation, paper_gear_pair

    pair = paper_gear_pair(1)
    torque = 150.0
    ex = jg.MeshExcitation(kbar=6e8, kappa=[0.0], phi=[0.0], dbar=torque / 0.028775 / 6e8,
                           delta=[0.0], psi=[0.0])
    r = np.asarray(pair.base_radii)
    train = jg.GearTrain(
        bodies=(jg.Body("pinion", 0.012), jg.Body("wheel", 0.129)),
        meshes=(jg.Mesh("m1", ("pinion", "wheel"), (20, 82), r, 0.169e-3, ex),),
        shafts=(), motor=jg.Motor(torque=torque), motor_body="pinion", load_body="wheel")
    fbar = float(train.mean_mesh_forces()[0])
    assert fbar == pytest.approx(torque / r[0], rel=1e-12)
    mods = Modifications(profile_crown_m=3e-6)
    out = jg.with_ltca_excitations(train, pairs={"m1": pair}, modifications={"m1": mods})
    direct = ltca_excitation(pair, mods, torque / r[0], name="m1")
    got = out.meshes[0].excitation
    np.testing.assert_allclose([got.kbar, got.dbar], [direct.kbar, direct.dbar], rtol=1e-9)
    np.testing.assert_allclose(np.asarray(got.kappa), np.asarray(direct.kappa), rtol=1e-9)
    with pytest.raises(jg.ParameterError, match="pairs: mesh 'm1' has neither"):
        jg.with_ltca_excitations(train)


# ---- labels and the driveline of a graph ------------------------------------------------------
def test_mesh_labels_and_coordinate_labels():
    """The labels the CLI's CSV and JSON columns (and the plots) use: the paper's q1, q2 for
    meshes named m1, m2 in order (its train and the worked examples), q_NAME otherwise; shafts
    by name."""
    from jaxgear.examples import example_train
    from jaxgear.model.graph import mesh_labels, paper_graph

    paper = paper_graph(jg.paper_train("A", 200.0))
    assert paper.mesh_labels() == ("q1", "q2") and paper.mesh_labels("F") == ("F1", "F2")
    assert paper.coordinate_labels(True) == ("q1", "q2", "driveline")
    stage = example_train("planetary")
    assert stage.mesh_labels()[:2] == ("q_stage.sp1", "q_stage.rp1")
    assert stage.mesh_labels("F") == tuple(f"F_{n}" for n in stage.mesh_names)
    assert mesh_labels(("m1", "m3")) == ("q_m1", "q_m3")          # not m1, m2 in order


def test_the_driveline_is_the_load_shaft():
    """The transient's driveline xi is the shaft carrying the load to ground, not the first
    [[shaft]] of the file: the compliant countershaft lists its countershaft first."""
    from jaxgear.analysis import transient as T
    from jaxgear.examples import example_train
    from jaxgear.model.equations import prepare

    train = example_train("compliant-countershaft")
    assert train.shaft_names == ("countershaft", "driveline")
    assert train.load_shaft == "driveline"
    assert example_train("single-stage").load_shaft == "driveline"
    assert example_train("three-stage").load_shaft == "driveline"
    # without a [load] body: the shaft to ground on the slowest body (the output)
    two = GearTrain((Body("pinion", I1), Body("wheel", I2)),
                    (Mesh("m", ("pinion", "wheel"), (Z1, Z2), np.array([R1, R2]), 50e-6,
                          _excitation(KBAR, 100.0 / R1 / KBAR)),),
                    (Shaft("motor_mount", ("pinion", GROUND), 1e3), Shaft("axle", ("wheel", GROUND), 2e5)),
                    jg.Motor(100.0), "pinion")
    assert two.load_shaft == "axle"
    # run_transient records it (the integration stubbed out: this checks the wiring only)
    model = jg.make_model("3dof")
    n = prepare(model, train)[1].n
    got = {}

    def fake_concat(histories, mean_force):
        got["n"] = len(histories)
        return "history"

    import unittest.mock as mock

    with mock.patch.object(T, "simulate", lambda *a, **k: mock.Mock(final_state=np.zeros(2 * n))), \
            mock.patch.object(T, "_concat", fake_concat):
        res = T.run_transient(train, model, 5000.0, T.reversal(200.0, -200.0, 0.05), 0.1,
                              start=np.zeros(2 * n))
    assert res.driveline == "driveline" and got["n"] == 1
    # the metrics read xi from that column
    hist = mock.Mock(half_backlash=np.zeros(2), q=np.zeros((5, 4)),
                     names=("m1", "m2", "countershaft", "driveline"))
    assert T.driveline_column(hist, "driveline") == 3 and T.driveline_column(hist) == 2
