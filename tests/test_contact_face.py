"""Tooth contact v2 (issue 13): slices coupled along the face, the tangent split by default,
calibration to a reference stiffness.

The coupling is checked against its closed forms (a concentrated load on a shear-coupled
foundation, a uniform load, the limit of no coupling), the complementarity of the coupled
load sharing, the paper's Tables 2 and 4, finite differences and the calibration target."""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear.contact import face as FC
from jaxgear.contact import ltca as L
from jaxgear.model import presets

UM = 1e-6
R = presets.paper_radii()


def forces(torque):
    """Static mesh forces (N) of docs/model.md 4: T / r1 and T r2 / (r1 r3)."""
    return (torque / R[0], torque * R[1] / (R[0] * R[2]))


def table(train, torque, j):
    return presets.EXCITATION_TABLES[train, torque][j - 1]


@pytest.fixture(scope="module")
def pairs():
    return L.paper_gear_pair(1), L.paper_gear_pair(2)


@pytest.fixture(scope="module")
def default(pairs):
    """Default contact model (coupled slices, tangent split) for Tables 2 and 4, and the
    independent-slice model with the same split for comparison."""
    out = {}
    for face in ("coupled", "independent"):
        for train, torque in (("A", 70.0), ("A", 200.0), ("B", 200.0), ("C", 200.0)):
            mods = L.table3_modifications(train)
            for j in (1, 2):
                sol = L.solve_contact(pairs[j - 1], mods[j - 1], forces(torque)[j - 1],
                                      face=FC.FACES[face]())
                out[face, train, torque, j] = (sol, L.excitation_from_contact(sol))
    return out


# ---- the coupling against its closed forms -------------------------------------------
def test_concentrated_load_spreads_with_the_decay_length():
    """A point load P at the middle of a face of width b with free ends on a foundation of
    constant stiffness k and decay length lambda: w(z) = P cosh((b/2 - |z|)/lambda) /
    (2 k lambda sinh(b / (2 lambda))), the Green's function of k w - k lambda^2 w'' = P delta."""
    b, lam, c = 40e-3, 3e-3, 2e-11          # m, m, m^2/N
    n = 801
    z = jnp.linspace(-b / 2, b / 2, n)
    h = b / (n - 1)
    dz = jnp.full(n, h).at[0].set(h / 2).at[-1].set(h / 2)
    kmat = FC.face_stiffness(z, dz, jnp.full(n, c), lam)
    p = 1000.0                                # N
    w = np.linalg.solve(np.asarray(kmat), np.zeros(n) + p * (np.arange(n) == n // 2))
    k = 1 / c
    zz = np.asarray(z)
    closed = p * np.cosh((b / 2 - np.abs(zz)) / lam) / (2 * k * lam * math.sinh(b / (2 * lam)))
    np.testing.assert_allclose(w, closed, rtol=2e-3, atol=1e-4 * closed.max())
    # far from the ends it decays as exp(-|z| / lambda): over 2 lambda by e^-2
    i = n // 2 + int(round(2 * lam / h))
    assert w[i] / w[n // 2] == pytest.approx(math.exp(-2.0), rel=2e-3)


def test_uniform_load_gives_the_uncoupled_answer():
    """The shear layer carries nothing under a uniform deflection (free ends), on the
    Gauss-Legendre nodes of a real contact line; and a spur pair without modifications,
    whose contact lines each lie at one roll position, shares its load exactly as
    independent slices do, with any decay length."""
    pair = L.paper_gear_pair(1)
    _, s, z, dz = L.contact_grid(pair, 8, 24)
    sc = L._slice_contact(pair, L.PotentialEnergyTooth(), s)
    c = jnp.full_like(s, 3e-11)
    kmat = FC.face_stiffness(z, dz, c, 5e-3)
    w = jnp.where(dz > 0, 1e-5, 0.0)
    np.testing.assert_allclose(np.asarray(jnp.einsum("...ij,...j->...i", kmat, w)),
                               np.asarray(jnp.where(dz > 0, dz * 1e-5 / c, 0.0)), rtol=1e-8,
                               atol=1e-12)
    assert sc.compliance.shape == s.shape
    spur = L.paper_gear_pair(1, helix_angle_rad=0.0, tip_radius_m=pair.tip_radius_m * 1.02)
    f = forces(200.0)[0]
    sols = [L.solve_contact(spur, L.Modifications(), f, cycle_points=16, line_points=16, face=face)
            for face in (L.IndependentSlices(), L.CoupledSlices(), L.CoupledSlices(decay_length_m=0.02))]
    for other in sols[1:]:
        np.testing.assert_allclose(np.asarray(other.loaded_te), np.asarray(sols[0].loaded_te), rtol=1e-9)
        np.testing.assert_allclose(np.asarray(other.stiffness), np.asarray(sols[0].stiffness), rtol=1e-7)


def test_no_coupling_limit_is_the_independent_model(pairs):
    """Decay length -> 0: the coupled solve tends to the independent one (train C, where
    the crowns concentrate the load and the coupling matters most)."""
    mods, f = L.table3_modifications("C")[0], forces(200.0)[0]
    kw = dict(cycle_points=16, line_points=24)
    ind = L.solve_contact(pairs[0], mods, f, face=L.IndependentSlices(), **kw)
    near = L.solve_contact(pairs[0], mods, f, face=L.CoupledSlices(decay_length_m=1e-6), **kw)
    np.testing.assert_allclose(np.asarray(near.loaded_te), np.asarray(ind.loaded_te), rtol=1e-6)
    np.testing.assert_allclose(np.asarray(near.stiffness), np.asarray(ind.stiffness), rtol=1e-5)
    full = L.solve_contact(pairs[0], mods, f, **kw)
    assert float(jnp.mean(full.stiffness)) < float(jnp.mean(ind.stiffness)) * 0.98


def test_coupled_load_sharing_is_complementary(pairs):
    """Train C with coupled slices: loads >= 0 adding up to Fbar; the tooth deflection w
    solves the foundation equation K w = dz f; every loaded slice obeys the Hertzian law at
    u = delta - g - w, every unloaded one has delta - g - w <= 0; the coupling unloads the
    crowned face ends further than independent slices do."""
    mods, f = L.table3_modifications("C")[0], forces(200.0)[0]
    pair = pairs[0]
    sol = L.solve_contact(pair, mods, f, cycle_points=16, line_points=24)
    ind = L.solve_contact(pair, mods, f, cycle_points=16, line_points=24, face=L.IndependentSlices())
    load, dz = np.asarray(sol.load), np.asarray(sol.width)
    on = dz > 0
    assert np.all(load >= 0)
    np.testing.assert_allclose((load * dz).sum(axis=(1, 2)), f, rtol=1e-12)
    kmat = FC.face_stiffness(sol.z, sol.width, sol.slices.compliance, FC.CoupledSlices().decay_length(pair))
    w = np.linalg.solve(np.asarray(kmat), (dz * load)[..., None])[..., 0]
    u = np.asarray(sol.loaded_te)[:, None, None] - np.asarray(sol.gap) - w
    loaded = on & (load > 0)
    assert np.all(u[on & ~loaded] <= 1e-12)
    local = eqx.tree_at(lambda c: c.compliance, sol.slices, jnp.zeros_like(sol.slices.compliance))
    u_law = np.asarray(L.WeberHertz().deflection(jnp.where(loaded, sol.load, 1.0), local))
    np.testing.assert_allclose(u_law[loaded], u[loaded], rtol=1e-7)
    assert loaded.sum() < (on & (np.asarray(ind.load) > 0)).sum()


# ---- the paper's tables ------------------------------------------------------------
def test_default_model_against_table2(default):
    """Default model (coupled slices, tangent split), train A: mesh 1 kbar and dbar within 5%
    of Table 2 at 70 and 200 N m; mesh 2 10-25% softer than Table 2 and within 7% of
    ISO 6336-1 (683 against 641 N/um; the accepted accuracy of the standard stiffness
    models, README), mesh 1 within 2% of ISO 6336-1 (649 against 644 N/um)."""
    for torque in (70.0, 200.0):
        _, ex = default["coupled", "A", torque, 1]
        t = table("A", torque, 1)
        assert float(ex.kbar) / 1e6 == pytest.approx(t["kbar"], rel=0.05)
        assert float(ex.dbar) / UM == pytest.approx(t["dbar"], rel=0.05)
        assert float(ex.kbar * ex.dbar) == pytest.approx(forces(torque)[0], rel=1e-3)
        _, ex2 = default["coupled", "A", torque, 2]
        assert -0.25 < float(ex2.kbar) / 1e6 / table("A", torque, 2)["kbar"] - 1 < -0.10
    for j, tol in ((1, 0.02), (2, 0.07)):
        iso = float(L.iso6336_mesh_stiffness(L.paper_gear_pair(j)))
        assert float(default["coupled", "A", 200.0, j][1].kbar) == pytest.approx(iso, rel=tol)


def _shift(default, face, train, j, what="kbar"):
    a = float(getattr(default[face, "A", 200.0, j][1], what))
    return float(getattr(default[face, train, 200.0, j][1], what)) / a - 1


def test_coupled_crowns_soften_the_mesh_like_table4(default):
    """Table 4 against Table 2: the crowns of B and C lower kbar by 1.0% and 5.4% on mesh 1,
    0.6% and 1.9% on mesh 2, and raise dbar. With coupled slices the shifts are within a
    factor two of the paper's on B mesh 1, C mesh 1 and C mesh 2; B mesh 2 (0.6% in the
    paper) moves the right way but by less (0.1%). Independent slices move them by under
    1% everywhere (about 0.0% on B)."""
    for train, j in (("B", 1), ("C", 1), ("C", 2)):
        paper = table(train, 200.0, j)["kbar"] / table("A", 200.0, j)["kbar"] - 1
        got = _shift(default, "coupled", train, j)
        assert 0.5 < got / paper < 2.0, (train, j, got, paper)
        assert _shift(default, "coupled", train, j, "dbar") > 0
    for train in "BC":
        for j in (1, 2):
            assert _shift(default, "coupled", train, j) < _shift(default, "independent", train, j) <= 1e-3
    assert -0.01 < _shift(default, "independent", "C", 1) < 0


def test_first_harmonics_against_table4(default):
    """First harmonics of kappa, delta and upsilon of trains B and C against Table 4: within a
    factor two where the paper's harmonic is a sizeable one; a first harmonic of the paper
    below 0.1 um (C mesh 1's delta_1 = 0.05 um, whose kappa_1 = 2.93 N/um follows from it by
    Eq. (9)) by its absolute difference, since there ours nearly cancels (0.016 um): a
    ratio of two small numbers says little. Every row of Tables 2 and 4 keeps Eq. (9)'s
    consequence kappa_1 = kbar delta_1 / dbar within 8%, so the preset's C mesh 1 row is
    the printed one (kappa_1 = 2.93, which the extracted text runs into kbar = 632)."""
    for (train, torque), rows in presets.EXCITATION_TABLES.items():
        for j, t in enumerate(rows, start=1):
            implied = t["kbar"] * t["delta"][0] / t["dbar"]
            assert abs(t["kappa"][0] / implied - 1) < 0.08, (train, torque, j, t["kappa"][0], implied)
    for train in "BC":
        for j in (1, 2):
            _, ex = default["coupled", train, 200.0, j]
            t = table(train, 200.0, j)
            got = {"kappa": float(ex.kappa[0]) / 1e6, "delta": float(ex.delta[0]) / UM,
                   "upsilon": float(ex.upsilon[0]) / UM}
            small = t["delta"][0] < 0.1                      # um
            for key, value in got.items():
                if small and key == "delta":
                    assert abs(value - t[key][0]) < 0.05, (train, j, key, value, t[key][0])
                elif small and key == "kappa":               # the same miss through Eq. (9)
                    assert abs(value - t[key][0]) < 0.05 * t["kbar"] / t["dbar"], (train, j, key, value)
                else:
                    assert 0.5 < value / t[key][0] < 2.0, (train, j, key, value, t[key][0])
    _, ex = default["coupled", "C", 200.0, 1]
    assert float(ex.kappa[0]) == pytest.approx(float(ex.kbar * ex.delta[0] / ex.dbar), rel=0.1)


#: Regression pins (this commit's values; the comparisons with Tables 2 and 4 above are the
#: physics): (face, train, torque N m, mesh) -> kbar N/um, dbar um, kappa_1 N/um, delta_1 um,
#: upsilon_1 um, kappa_2 N/um, delta_2 um of the default model (tangent split) with coupled
#: and with independent slices. Update them only with a reason in the commit.
PINNED = {
    ("coupled", "A", 70.0, 1): (623.2405274, 3.904790299, 15.45657047, 0.09537497199, 0.005148792205, 8.683113028, 0.05298083537),
    ("coupled", "A", 70.0, 2): (652.5187703, 9.808410898, 17.29279906, 0.2562363326, 0.01503862585, 8.861964052, 0.1293639735),
    ("coupled", "A", 200.0, 1): (649.4472246, 10.70622218, 15.83028385, 0.2570478234, 0.01471711146, 8.962374441, 0.1439734114),
    ("coupled", "A", 200.0, 2): (682.5764631, 26.78958532, 17.75329203, 0.6869426335, 0.04300542933, 9.173753588, 0.3499150243),
    ("coupled", "B", 200.0, 1): (645.1406456, 10.77632674, 12.63765227, 0.2083750049, 0.2102653231, 7.774567684, 0.1275668336),
    ("coupled", "B", 200.0, 2): (682.0603532, 26.80961918, 17.53670459, 0.6796590164, 0.3642944263, 9.100827055, 0.3478371726),
    ("coupled", "C", 200.0, 1): (617.3506382, 11.25966924, 0.9384326514, 0.01594504364, 0.1739321032, 7.894922356, 0.1439958536),
    ("coupled", "C", 200.0, 2): (674.8700515, 27.09098949, 13.450703, 0.5337802707, 0.5657778308, 7.451019578, 0.2934308617),
    ("independent", "A", 70.0, 1): (622.5883581, 3.908880842, 15.44638061, 0.09551379074, 0.005203333878, 8.666915066, 0.05299207736),
    ("independent", "A", 70.0, 2): (652.0055518, 9.8161287, 17.27578009, 0.2563911838, 0.01517006199, 8.848271464, 0.1293688726),
    ("independent", "A", 200.0, 1): (648.8681567, 10.71577516, 15.8164891, 0.2572867954, 0.01486862554, 8.947689319, 0.1439944295),
    ("independent", "A", 200.0, 2): (682.1568659, 26.8060514, 17.7335852, 0.6870331621, 0.04335189366, 9.161757855, 0.3498959292),
    ("independent", "B", 200.0, 1): (648.6915256, 10.71862991, 15.67462945, 0.2551307812, 0.2648140549, 8.905585478, 0.1434390138),
    ("independent", "B", 200.0, 2): (682.1909509, 26.80471221, 17.73534686, 0.6870350922, 0.3666665325, 9.16095181, 0.3498300742),
    ("independent", "C", 200.0, 1): (643.5010959, 10.80325845, 9.623413471, 0.1586883772, 0.4336914988, 8.309355481, 0.1377299174),
    ("independent", "C", 200.0, 2): (681.8562327, 26.81761334, 17.49870353, 0.6785780397, 0.7609124678, 9.098248518, 0.3479529143),
}


def test_table_values_are_pinned(default):
    """Today's values at 1e-6: the paper comparisons allow a factor two on the harmonics and
    on the crowns' shifts, so a change of several times would pass them; not these."""
    for key, want in PINNED.items():
        ex = default[key][1]
        got = (float(ex.kbar) / 1e6, float(ex.dbar) / UM, float(ex.kappa[0]) / 1e6, float(ex.delta[0]) / UM,
               float(ex.upsilon[0]) / UM, float(ex.kappa[1]) / 1e6, float(ex.delta[1]) / UM)
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-9, err_msg=str(key))


# ---- gradients ---------------------------------------------------------------------
def test_coupled_gradients_against_finite_differences(pairs):
    """jacfwd of kbar, dbar, upsilon_1 through the coupled load sharing and the tangent
    split with respect to the profile crown, the lead crown and the decay length, against
    central differences taken where no slice enters or leaves contact within the step.
    Where one does, the response bends sharply (the slope of Weber's line contact vanishes
    only as 1/ln(1/f)), so the step is small: the difference converges as h^2 to jacfwd."""
    pair, f = pairs[0], forces(200.0)[0]

    def solve(x):
        mods = L.Modifications(profile_crown_m=x[0] * UM, lead_crown_m=x[1] * UM)
        return L.solve_contact(pair, mods, f, cycle_points=24, line_points=24,
                               face=L.CoupledSlices(decay_length_m=x[2] * 1e-3))

    def out(x):
        ex = L.excitation_from_contact(solve(x))
        return jnp.stack([ex.kbar / 1e6, ex.dbar / UM, ex.upsilon[0] / UM])

    x0 = jnp.array([6.0, 9.0, 7.0])
    jac = np.asarray(jax.jacfwd(out)(x0))
    h = 3e-5
    for i in range(3):
        lo, hi = (np.asarray(solve(x0.at[i].add(e)).load) > 0 for e in (-h, h))
        assert np.array_equal(lo, hi)
    fd = np.stack([(out(x0.at[i].add(h)) - out(x0.at[i].add(-h))) / (2 * h) for i in range(3)], 1)
    np.testing.assert_allclose(jac, fd, rtol=1e-3, atol=1e-6 * np.abs(fd).max())
    assert jac[0, 1] < 0 and jac[0, 2] < 0          # lead crown and coupling soften the mesh


# ---- calibration ---------------------------------------------------------------------
def test_calibration_hits_the_reference_and_keeps_gradients(pairs):
    """Calibrating mesh 2 to the paper's 831 N/um: kbar within 0.5% (the fit runs to 1e-6);
    the scale is a leaf, d kbar / d lead crown of the calibrated model against central
    differences; kbar scales exactly with the scale for a linear slice law on unmodified
    teeth (every slice in contact whatever the deflection)."""
    pair, f = pairs[1], forces(200.0)[1]
    mods = L.table3_modifications("B")[1]
    cal = L.calibrated_pair(pair, mods, f, 831e6)
    scale = float(cal.stiffness_scale)
    assert 1.1 < scale < 1.4
    ex = L.ltca_excitation(cal, mods, f)
    assert float(ex.kbar) / 1e6 == pytest.approx(831.0, rel=5e-3)

    def kbar(c):
        m = eqx.tree_at(lambda m: m.lead_crown_m, mods, c)
        return L.ltca_excitation(cal, m, f).kbar / 1e6

    c0, h = 7.0 * UM, 3e-5 * UM      # a small step: see test_coupled_gradients_against_...
    g = float(jax.grad(kbar)(c0))
    fd = (float(kbar(c0 + h)) - float(kbar(c0 - h))) / (2 * h)
    assert g == pytest.approx(fd, rel=1e-3) and g < 0
    lin = dict(hertz=L.LinearHertz(), cycle_points=16, line_points=16)
    plain = L.Modifications()          # every slice in contact at any scale
    k1 = float(L.ltca_excitation(pair, plain, f, **lin).kbar)
    k2 = float(L.ltca_excitation(eqx.tree_at(lambda p: p.stiffness_scale, pair, 1.7), plain, f, **lin).kbar)
    assert k2 == pytest.approx(1.7 * k1, rel=1e-9)
    with pytest.raises(jg.ParameterError, match="kbar_n_per_m"):
        L.calibrate_stiffness_scale(pair, mods, f, -5.0)
    with pytest.raises(jg.ParameterError, match="stiffness_scale"):
        L.paper_gear_pair(2, stiffness_scale=0.0)
