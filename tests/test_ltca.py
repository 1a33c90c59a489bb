"""Tooth contact model (issue 6): contact-line geometry in closed form, the linear limit,
the paper's Tables 2 and 4, ISO 6336-1, complementarity, the unloaded TE in closed form,
gradients against finite differences (contact model and end to end through the
dynamics), the CSV import and the command-line pieces.

These tests pin the first contact model, independent slices with either split, which
stays an option (``face=IndependentSlices()``); ``solve`` and ``excite`` below default
to it with the secant split. The default model (coupled slices, tangent split) is
tested in test_contact_face.py, and end to end through the dynamics here."""

import argparse
import functools
import json
import math
from pathlib import Path

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear.contact import ltca as L
from jaxgear.model import presets
from jaxgear.cli.ltca import add_ltca_command, apply_excitation, modifications_from_args
from jaxgear.contact.te_import import fit_fourier, read_excitation_csv

UM = 1e-6
DATA = Path(__file__).parent / "data"
IND = L.IndependentSlices()
solve = functools.partial(L.solve_contact, face=IND, definition="secant")
excite = functools.partial(L.ltca_excitation, face=IND, definition="secant")
R = presets.paper_radii()


def forces(torque):
    """Static mesh forces (N) of docs/model.md 4: T / r1 and T r2 / (r1 r3)."""
    return (torque / R[0], torque * R[1] / (R[0] * R[2]))


@pytest.fixture(scope="module")
def pairs():
    return L.paper_gear_pair(1), L.paper_gear_pair(2)


def _table_solutions(pairs, definition="secant"):
    """{(train, torque, mesh): (solution, excitation)} for Tables 2 and 4."""
    out = {}
    for train, torque in (("A", 70.0), ("A", 200.0), ("B", 200.0), ("C", 200.0)):
        mods = L.table3_modifications(train)
        for j in (1, 2):
            sol = solve(pairs[j - 1], mods[j - 1], forces(torque)[j - 1], definition=definition)
            out[train, torque, j] = (sol, L.excitation_from_contact(sol, name=f"mesh{j}"))
    return out


@pytest.fixture(scope="module")
def paper(pairs):
    """Solutions and excitations for Table 2 (A at 70, 200 N m) and Table 4 (B, C at 200 N m)."""
    return _table_solutions(pairs)


def table(train, torque, j):
    return presets.EXCITATION_TABLES[train, torque][j - 1]


# ---- geometry of the contact lines --------------------------------------------------
def test_contact_ratios_of_table1(pairs):
    """eps_alpha, eps_beta from Table 1 by hand (ISO 21771): 1.279 / 2.223 and 1.292 / 2.235."""
    for pair, (ea, eb) in zip(pairs, ((1.279, 2.223), (1.292, 2.235))):
        assert float(pair.transverse_contact_ratio) == pytest.approx(ea, abs=2e-3)
        assert float(pair.overlap_ratio) == pytest.approx(eb, abs=2e-3)


def test_total_contact_line_length_closed_form(pairs):
    """Mean total contact length over a cycle is eps_alpha b / cos(beta_b) for any overlap;
    with an integer overlap ratio it is constant (the lines tile the zone)."""
    pair = pairs[0]
    cb = math.cos(float(pair.base_helix_angle))
    _, _, _, dz = L.contact_grid(pair, 256, 8)
    length = np.asarray(jnp.sum(dz, axis=(1, 2))) / cb
    b = float(pair.face_width_m)
    assert length.mean() == pytest.approx(float(pair.transverse_contact_ratio) * b / cb, rel=1e-4)
    assert np.ptp(length) / length.mean() > 0.05          # Table 1: eps_beta = 2.22 varies
    b2 = 2 * float(pair.base_pitch) / math.tan(float(pair.base_helix_angle))
    flat = L.paper_gear_pair(1, face_width_m=b2)
    assert float(flat.overlap_ratio) == pytest.approx(2.0)
    _, _, _, dz = L.contact_grid(flat, 256, 8)
    length = np.asarray(jnp.sum(dz, axis=(1, 2))) / cb
    assert np.ptp(length) / length.mean() < 1e-9


# ---- the linear limit -----------------------------------------------------------------
def test_linear_mesh_stiffness_closed_forms(pairs):
    """Linear slices, no modifications: k(t) = sum of slice stiffnesses, so
    (a) kbar = (b / p_bt) * integral of the pair stiffness along the path of contact;
    (b) an integer overlap ratio makes k constant even though k varies along the profile;
    (c) the deflection is exactly proportional to the load."""
    pair = pairs[0]
    lin = L.LinearHertz()
    sol = solve(pair, L.Modifications(), 5000.0, hertz=lin)
    s_a, s_e = (float(v) for v in pair.path)
    s = jnp.linspace(s_a, s_e, 4001)
    sc = eqx.filter_jit(L._slice_contact)(pair, L.PotentialEnergyTooth(), s)
    k_line = np.asarray(1.0 / lin._c(sc))                  # N/m per m of face width
    integral = np.sum((k_line[1:] + k_line[:-1]) / 2 * np.diff(np.asarray(s)))
    kbar_closed = float(pair.face_width_m) / float(pair.base_pitch) * integral
    assert float(jnp.mean(sol.stiffness)) == pytest.approx(kbar_closed, rel=2e-4)
    assert np.ptp(k_line) / k_line.mean() > 0.2            # strongly varying along the profile
    b2 = 2 * float(pair.base_pitch) / math.tan(float(pair.base_helix_angle))
    flat = solve(L.paper_gear_pair(1, face_width_m=b2), L.Modifications(), 5000.0,
                           hertz=lin)
    k = np.asarray(flat.stiffness)
    assert np.ptp(k) / k.mean() < 2e-4
    assert np.ptp(np.asarray(sol.stiffness)) / k.mean() > 0.02
    double = solve(pair, L.Modifications(), 10000.0, hertz=lin)
    np.testing.assert_allclose(np.asarray(double.deflection), 2 * np.asarray(sol.deflection), rtol=1e-12)


# ---- the paper's tables ------------------------------------------------------------
@pytest.mark.parametrize("torque", [70.0, 200.0])
def test_train_a_against_table2(paper, torque):
    """Mesh 1 kbar and dbar within 15% of Table 2. Mesh 2 is 13-21% softer than the
    paper's deformable-body model (its 831 N/um is 24% stiffer per unit face width than
    mesh 1 at equal line load; neither the potential-energy model nor ISO 6336-1 gives
    more than about 5%), so mesh 2 is held to 25% here and to ISO 6336-1 below."""
    for j, tol in ((1, 0.15), (2, 0.25)):
        _, ex = paper["A", torque, j]
        t = table("A", torque, j)
        assert float(ex.kbar) / 1e6 == pytest.approx(t["kbar"], rel=tol)
        assert float(ex.dbar) / UM == pytest.approx(t["dbar"], rel=tol / (1 - tol))
        # Eq. (9): kbar dbar = Fbar to second order in the fluctuation
        assert float(ex.kbar * ex.dbar) == pytest.approx(forces(torque)[j - 1], rel=1e-3)
        np.testing.assert_array_equal(np.asarray(ex.upsilon), 0.0)  # perfect involutes


def test_stiffness_grows_with_load_like_table2(paper):
    """Hertzian flattening: kbar(200 N m) > kbar(70 N m) on both meshes (Table 2: +6.2%, +9.1%)."""
    for j in (1, 2):
        gain = float(paper["A", 200.0, j][1].kbar / paper["A", 70.0, j][1].kbar) - 1
        assert 0.02 < gain < 0.12


def test_iso6336_cross_check(paper, pairs):
    """The mean mesh stiffness is within 10% of ISO 6336-1 method B (c_gamma_alpha b)."""
    for j in (1, 2):
        iso = float(L.iso6336_mesh_stiffness(pairs[j - 1]))
        assert float(paper["A", 200.0, j][1].kbar) == pytest.approx(iso, rel=0.10)


def test_first_harmonics_of_train_a(paper):
    """kappa_1, delta_1 within a factor 3 of Table 2, and phi_1 = psi_1 + pi (Eq. 9)."""
    for torque in (70.0, 200.0):
        for j in (1, 2):
            _, ex = paper["A", torque, j]
            t = table("A", torque, j)
            assert 1 / 3 < float(ex.kappa[0]) / 1e6 / t["kappa"][0] < 3
            assert 1 / 3 < float(ex.delta[0]) / UM / t["delta"][0] < 3
            d = math.remainder(float(ex.phi[0] - ex.psi[0]) - math.pi, 2 * math.pi)
            assert d == pytest.approx(0.0, abs=0.02)


def test_table4_trends(paper):
    """Crowning lowers kbar, raises dbar and makes eps non-zero; first harmonics of
    kappa, delta, upsilon within an order of magnitude of Table 4."""
    for j in (1, 2):
        exs = {tr: paper[tr, 200.0, j][1] for tr in "ABC"}
        k = [float(exs[tr].kbar) for tr in "ABC"]
        d = [float(exs[tr].dbar) for tr in "ABC"]
        assert k[0] > k[1] > k[2] and d[0] < d[1] < d[2]
        for tr in "BC":
            t = table(tr, 200.0, j)
            ex = exs[tr]
            assert float(ex.upsilon[0]) > 0.05 * UM
            for got, want in ((float(ex.kappa[0]) / 1e6, t["kappa"][0]),
                              (float(ex.delta[0]) / UM, t["delta"][0]),
                              (float(ex.upsilon[0]) / UM, t["upsilon"][0])):
                assert 0.1 < got / want < 10


#: Regression pins (this commit's values; the paper comparisons above are the physics):
#: (train, torque N m, mesh) -> kbar N/um, dbar um, kappa_1 N/um, delta_1 um, upsilon_1 um,
#: kappa_2 N/um, delta_2 um of the independent-slice, secant model of the ``paper`` fixture.
#: A change of the model moves them; update them only with a reason in the commit.
PINNED = {
    ("A", 70.0, 1): (599.4790149, 4.059609074, 15.10257471, 0.1007169485, 0, 8.414957727, 0.05546469316),
    ("A", 70.0, 2): (625.6854599, 10.22918811, 16.85211248, 0.2715604148, 0, 8.568411749, 0.1359501352),
    ("A", 200.0, 1): (623.793018, 11.14665685, 15.46399773, 0.2721548626, 0, 8.680112446, 0.1510556794),
    ("A", 200.0, 2): (653.3833305, 27.98692301, 17.29753598, 0.7303823477, 0, 8.862970044, 0.3686922291),
    ("B", 200.0, 1): (493.6440568, 14.08382206, 10.58041128, 0.2982563863, 0.3079461876, 4.966480504, 0.1371113813),
    ("B", 200.0, 2): (569.5096129, 32.10553709, 13.39192433, 0.7454426905, 0.4250888534, 6.462483243, 0.3530922499),
    ("C", 200.0, 1): (408.9971158, 16.99798858, 8.285412515, 0.3408858403, 0.6158923752, 3.145536706, 0.1252576629),
    ("C", 200.0, 2): (504.9244435, 36.2100264, 10.83067726, 0.7678204773, 0.8501777067, 4.891874798, 0.3391325972),
}


def test_table_values_are_pinned(paper):
    """Today's values at 1e-6: the comparisons with Tables 2 and 4 are loose (factors of 3
    and 10 on the harmonics), so a change of several times would pass them; not these."""
    for key, want in PINNED.items():
        ex = paper[key][1]
        got = (float(ex.kbar) / 1e6, float(ex.dbar) / UM, float(ex.kappa[0]) / 1e6, float(ex.delta[0]) / UM,
               float(ex.upsilon[0]) / UM, float(ex.kappa[1]) / 1e6, float(ex.delta[1]) / UM)
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-9, err_msg=str(key))


def test_table4_phase_pattern(paper):
    """As in Table 4 (B, and C on mesh 2), eps is in phase with k: theta_1 = phi_1, and
    q_s in antiphase (psi_1 = phi_1 + pi, Eq. 9). The time origin is arbitrary, so only
    such relative phases can be compared with the paper."""
    for tr, j in (("B", 1), ("B", 2), ("C", 2)):
        ex = paper[tr, 200.0, j][1]
        t = table(tr, 200.0, j)
        for got in (float(ex.theta[0] - ex.phi[0]), t["theta"][0] - t["phi"][0]):
            assert math.remainder(got, 2 * math.pi) == pytest.approx(0.0, abs=0.05)


def test_tip_relief_has_an_optimum_near_the_deflection(pairs):
    """Classic design rule: a tip relief about the static deflection (here 10 um at
    11 um) nearly cancels the first TE harmonic; less or more relief leaves more."""
    pair, fbar = pairs[0], forces(200.0)[0]
    d1 = {ca: float(excite(pair, L.Modifications(tip_relief_m=ca * UM), fbar).delta[0])
          for ca in (0.0, 5.0, 10.0, 20.0)}
    assert d1[10.0] < 0.1 * d1[0.0]
    assert d1[10.0] < d1[5.0] < d1[0.0] and d1[20.0] > d1[10.0]
    g = L.separation(pair, L.Modifications(tip_relief_m=4 * UM, tip_relief_length_m=2e-3,
                                           tip_relief_shape="parabolic"),
                     jnp.asarray(pair.path[1]) - jnp.array([0.0, 1e-3, 2e-3]), 0.0)
    np.testing.assert_allclose(np.asarray(g) / UM, [4.0, 1.0, 0.0], atol=1e-12)


# ---- the tangent definition of k, q_s and eps --------------------------------------
@pytest.fixture(scope="module")
def tangent(pairs):
    """As ``paper``, with ``definition="tangent"``."""
    return _table_solutions(pairs, "tangent")


def test_tangent_definition_is_the_small_vibration_stiffness(tangent, paper, pairs):
    """k = dF/d delta against a central difference of the loaded TE in the force (train C,
    where edge slices unload: to 1e-6 at 90% of the cycle points, 5e-4 where a slice enters
    contact within the step); q_s = Fbar / k and delta = eps + q_s at every cycle point; the
    loaded TE (the static position) is the secant definition's."""
    sol, _ = tangent["C", 200.0, 1]
    sec, _ = paper["C", 200.0, 1]
    f, h = forces(200.0)[0], 1e-4
    mods = L.table3_modifications("C")[0]
    up, dn = (solve(pairs[0], mods, f * (1 + e), definition="tangent") for e in (h, -h))
    fd = 2 * h * f / (np.asarray(up.loaded_te) - np.asarray(dn.loaded_te))
    rel = np.abs(np.asarray(sol.stiffness) / fd - 1)
    # where an edge slice enters contact within +-h the difference straddles a kink
    assert np.mean(rel < 1e-6) > 0.9 and rel.max() < 5e-4
    np.testing.assert_allclose(np.asarray(sol.stiffness * sol.deflection), f, rtol=1e-12)
    np.testing.assert_allclose(np.asarray(sol.unloaded_te + sol.deflection), np.asarray(sol.loaded_te),
                               rtol=1e-12)
    np.testing.assert_allclose(np.asarray(sol.loaded_te), np.asarray(sec.loaded_te), rtol=1e-12)
    with pytest.raises(jg.ParameterError, match="definition = 'chord'"):
        solve(pairs[0], mods, f, definition="chord")


def test_tangent_eps_is_the_stiffness_weighted_gap_for_a_linear_law(pairs):
    """Linear slice law (LinearHertz), every slice in contact: delta = (F + sum k_p g_p dz_p) /
    sum k_p dz_p, so the tangent eps is the stiffness-weighted mean gap, and with no
    modification it is zero and both definitions coincide."""
    pair, f = pairs[0], forces(200.0)[0]
    hz = L.LinearHertz()
    mods = L.Modifications(profile_crown_m=1.0 * UM, lead_crown_m=2.0 * UM)
    sol = solve(pair, mods, f, hertz=hz, definition="tangent")
    w, g = np.asarray(sol.width), np.asarray(sol.gap)
    assert np.all(np.asarray(sol.load)[w > 0] > 0)              # every slice in contact
    kp = np.asarray(hz.force(jnp.ones_like(sol.gap), sol.slices))   # slope of the linear law
    want = (w * kp * g).sum(axis=(1, 2)) / (w * kp).sum(axis=(1, 2))
    np.testing.assert_allclose(np.asarray(sol.unloaded_te), want, rtol=1e-9)
    plain = [solve(pair, L.Modifications(), f, hertz=hz, definition=d) for d in L.DEFINITIONS]
    np.testing.assert_allclose(np.asarray(plain[1].stiffness), np.asarray(plain[0].stiffness), rtol=1e-9)
    assert np.max(np.abs(np.asarray(plain[1].unloaded_te))) < 1e-9 * np.max(np.asarray(plain[0].deflection))


def test_tangent_definition_against_tables_2_and_4(tangent):
    """Tangent definition: mesh 1 kbar and dbar within 5% of Table 2 at 70 and 200 N m and of
    Table 4 (B, C); the crowns move kbar and dbar by under 1.5% (Table 4: 1-6%), where the
    secant definition moves them by 15-40%; eps of B, C within a factor 3 of Table 4 on its
    first harmonic. Mesh 2 stays 14-18% softer than the paper (see test_train_a_against_table2)."""
    for key in (("A", 70.0), ("A", 200.0), ("B", 200.0), ("C", 200.0)):
        _, ex = tangent[key + (1,)]
        t = table(*key, 1)
        assert float(ex.kbar) / 1e6 == pytest.approx(t["kbar"], rel=0.05), key
        assert float(ex.dbar) / UM == pytest.approx(t["dbar"], rel=0.05), key
        _, ex2 = tangent[key + (2,)]
        assert -0.20 < float(ex2.kbar) / 1e6 / table(*key, 2)["kbar"] - 1 < -0.10, key
    for j in (1, 2):
        k = [float(tangent[tr, 200.0, j][1].kbar) for tr in "ABC"]
        d = [float(tangent[tr, 200.0, j][1].dbar) for tr in "ABC"]
        assert max(abs(x / k[0] - 1) for x in k) < 0.015 and max(abs(x / d[0] - 1) for x in d) < 0.015
        for tr in "BC":
            got = float(tangent[tr, 200.0, j][1].upsilon[0]) / UM
            assert 1 / 3 < got / table(tr, 200.0, j)["upsilon"][0] < 3, (tr, j)


def test_tangent_definition_gradient_against_finite_differences(pairs):
    """d kbar / d crown and d upsilon_1 / d crown of the tangent definition (forward mode
    through the implicit load sharing and the slice law's slope) against central differences."""
    pair, f = pairs[0], forces(200.0)[0]

    def out(c):
        ex = excite(pair, L.Modifications(profile_crown_m=c, lead_crown_m=c), f,
                               definition="tangent")
        return jnp.stack([ex.kbar / 1e6, ex.upsilon[0] / UM, ex.dbar / UM])

    c0, h = 8.0 * UM, 1e-3 * UM
    jac = np.asarray(jax.jacfwd(out)(c0))
    fd = (np.asarray(out(c0 + h)) - np.asarray(out(c0 - h))) / (2 * h)
    np.testing.assert_allclose(jac, fd, rtol=1e-4, atol=1e-6 * np.abs(fd).max())


# ---- the solve itself ----------------------------------------------------------------
def test_load_sharing_is_complementary(paper, pairs):
    """Train C: loads >= 0, the loads add up to Fbar, every loaded slice obeys its
    force-approach law at u = delta - g, every unloaded slice has u <= 0."""
    sol, _ = paper["C", 200.0, 1]
    f = np.asarray(sol.load)
    w = np.asarray(sol.width)
    u = np.asarray(sol.loaded_te)[:, None, None] - np.asarray(sol.gap)
    on = w > 0
    assert np.all(f >= 0)
    np.testing.assert_allclose(np.sum(f * w, axis=(1, 2)), forces(200.0)[0], rtol=1e-12)
    loaded = on & (f > 0)
    assert np.all(u[on & (f == 0)] <= 0) and np.all(u[loaded] > 0)
    assert 0.2 < loaded.sum() / on.sum() < 0.95             # partial contact under the crowns
    u_law = np.asarray(L.WeberHertz().deflection(jnp.where(loaded, sol.load, 1.0), sol.slices))
    np.testing.assert_allclose(u_law[loaded], u[loaded], rtol=1e-9)


def test_unloaded_te_closed_form(paper, pairs):
    """Parabolic crowns: eps(rho) = min over contact lines of the separation quadratic
    A (s - s_m)^2 + B z^2 along s = c_n + z tan(beta_b), minimised in closed form."""
    sol, _ = paper["C", 200.0, 1]
    pair = pairs[0]
    s_a, s_e = (float(v) for v in pair.path)
    half = (s_e - s_a) / 2
    b, t, pbt = float(pair.face_width_m), math.tan(float(pair.base_helix_angle)), float(pair.base_pitch)
    a_ = 10 * UM / half ** 2
    b_ = 10 * UM / (b / 2) ** 2
    rho = np.asarray(sol.cycle)
    best = np.full(rho.shape, np.inf)
    for n in range(-4, 6):
        c = s_a + (rho + n) * pbt - (s_a + half)            # centre offset of line n at z = 0
        lo = np.maximum(-b / 2, (s_a - (c + s_a + half)) / t)
        hi = np.minimum(b / 2, (s_e - (c + s_a + half)) / t)
        zs = np.clip(-a_ * t * c / (a_ * t * t + b_), lo, hi)
        q = a_ * (c + t * zs) ** 2 + b_ * zs ** 2
        best = np.where(hi > lo, np.minimum(best, q), best)
    np.testing.assert_allclose(np.asarray(sol.unloaded_te), best, atol=0.02 * UM)
    assert best.max() > 1.0 * UM


# ---- gradients ------------------------------------------------------------------------
def test_gradients_against_finite_differences(pairs):
    """jacfwd of kbar, dbar, delta_1, upsilon_1 with respect to the profile crown, lead
    crown, tip relief and the mesh force, against central differences (reverse mode is
    checked end to end below)."""
    pair = pairs[0]

    def f(x):
        mods = L.Modifications(profile_crown_m=x[0] * UM, lead_crown_m=x[1] * UM, tip_relief_m=x[2] * UM)
        ex = excite(pair, mods, x[3] * 1e3)
        return jnp.stack([ex.kbar / 1e6, ex.dbar / UM, ex.delta[0] / UM, ex.upsilon[0] / UM])

    x0 = jnp.array([8.0, 6.0, 4.0, forces(200.0)[0] / 1e3])
    jac = jax.jacfwd(f)(x0)
    steps = np.array([2e-3, 2e-3, 2e-3, 1e-4])
    fd = np.stack([(f(x0.at[i].add(h)) - f(x0.at[i].add(-h))) / (2 * h) for i, h in enumerate(steps)], 1)
    np.testing.assert_allclose(np.asarray(jac), fd, rtol=2e-5, atol=1e-7 * np.abs(fd).max())
    assert np.all(np.asarray(jac[0, :3]) < 0) and np.all(np.asarray(jac[1, :3]) > 0)


def test_end_to_end_gradient_crown_to_band_rms(pairs):
    """d(band rms of q1)/d(crown) through the default contact model (coupled slices) + NTI
    dynamics, against central differences. The crown c scales Table 3's pattern (mesh 1: c, mesh 2: 1.4 c, profile
    and lead); speeds 4300-4500 rpm put the mesh-1 order on fn1, ripple 0.1, smooth law.
    Fixed steps, so the discrete solution is smooth in c. The step is t1 / (n + 1/2):
    when t1 is a whole number of steps the last step degenerates to a rounding error,
    and reverse mode with diffrax 0.7.2's recursive checkpointing was then 1e-3 off."""
    base = jg.paper_train("A", 200.0, ripple=0.1)
    model = jg.make_model("nti", "smooth")
    rpms = jnp.array([4300.0, 4500.0])
    ts = jnp.linspace(0.006, 0.010, 41)

    def band_rms(c):
        mods = (L.Modifications(profile_crown_m=c * UM, lead_crown_m=c * UM),
                L.Modifications(profile_crown_m=1.4 * c * UM, lead_crown_m=1.4 * c * UM))
        s = L.with_ltca_excitations(base, mods, pairs=pairs)
        y0 = jg.static_equilibrium(model, s)

        def one(rpm):
            steps = jnp.floor(ts[-1] * 48 * 20 * rpm / 60) + 0.5   # about 48 per mesh period
            sol = diffrax.diffeqsolve(
                diffrax.ODETerm(jg.vector_field), diffrax.Tsit5(), 0.0, ts[-1], ts[-1] / steps, y0,
                args=(model, s, 2 * jnp.pi * rpm / 60), saveat=diffrax.SaveAt(ts=ts),
                stepsize_controller=diffrax.ConstantStepSize(), max_steps=1024)
            return jg.rms_about_mean(sol.ys[:, 0])

        return jnp.mean(jax.vmap(one)(rpms)) / UM

    vg = jax.jit(jax.value_and_grad(band_rms))
    v0, grad = vg(7.5)
    # default contact model (coupled slices, tangent split). A slice entering contact
    # bends the response sharply (the slope of Weber's line contact vanishes only as
    # 1/ln(1/f)), so the difference needs a small step: at 7.5 um it converges as h^2,
    # 13% off at h = 1e-3 um, 5e-4 at 1e-4, 4e-6 at 1e-5 (measured)
    h = 1e-5
    fd = (vg(7.5 + h)[0] - vg(7.5 - h)[0]) / (2 * h)
    assert float(grad) == pytest.approx(float(fd), rel=2e-5)
    assert float(vg(10.0)[0]) > float(v0) > float(vg(5.0)[0])  # crowning raises this resonance


# ---- CSV import -------------------------------------------------------------------------
def test_csv_import_recovers_known_series():
    """tests/data/synthetic_te_roll.csv: uneven roll-angle samples of known series."""
    ex = read_excitation_csv(DATA / "synthetic_te_roll.csv", teeth=20)
    np.testing.assert_allclose(float(ex.kbar) / 1e6, 650, rtol=1e-10)
    np.testing.assert_allclose(np.asarray(ex.kappa) / 1e6, [12, 3, 1.5], rtol=1e-8)
    np.testing.assert_allclose(np.asarray(ex.phi), [0.3, -1.1, 2.0], atol=1e-8)
    np.testing.assert_allclose(float(ex.dbar) / UM, 10.5, rtol=1e-10)
    np.testing.assert_allclose(np.asarray(ex.delta) / UM, [0.2, 0.05, 0.04], rtol=1e-7)
    np.testing.assert_allclose(np.asarray(ex.psi), [-2.8, 2.4, -2.4], atol=1e-7)
    np.testing.assert_allclose(np.asarray(ex.upsilon) / UM, [0.26, 0.02, 0.08], rtol=1e-7)
    np.testing.assert_allclose(np.asarray(ex.theta), [0.26, -0.09, 0.68], atol=1e-7)


def test_csv_without_stiffness_uses_eq9(tmp_path):
    rho = np.arange(32) / 32
    qs = 10 + 0.2 * np.cos(2 * np.pi * rho + 0.5)
    f = tmp_path / "te.csv"
    f.write_text("cycle,qs_um\n" + "\n".join(f"{r},{q}" for r, q in zip(rho, qs)))
    ex = read_excitation_csv(f, force_n=7000.0)
    k = 7000.0 / (qs * UM)
    a0, a, p = fit_fourier(rho, k, 3)
    assert float(ex.kbar) == pytest.approx(a0, rel=1e-12)
    np.testing.assert_allclose(np.asarray(ex.kappa), a, rtol=1e-10)
    assert float(ex.phi[0]) == pytest.approx(0.5 - math.pi, abs=1e-9)  # k = Fbar / q_s: opposite phase


@pytest.mark.parametrize("text, kwargs, needle", [
    ("cycle,qs_um,foo\n0,1,2\n", {}, "unknown column 'foo'"),
    ("qs_um,k_n_per_um\n1,600\n", {}, "missing the position column"),
    ("roll_deg,qs_um,k_n_per_um\n" + "".join(f"{i},10,600\n" for i in range(9)), {}, "pinion tooth count"),
    ("cycle,qs_um,k_n_per_um\n0,10,600\n0.5,10,600\n", {}, "need at least 7"),
    ("cycle,qs_um\n" + "".join(f"{i / 9},10\n" for i in range(9)), {}, "mean mesh force"),
    ("cycle,qs_um,k_n_per_um\n0,10,x\n", {}, "line 2: 'x' is not a number"),
    ("cycle,qs_um,lte_um\n0,1,1\n", {}, "not both"),
])
def test_csv_errors_name_the_problem(tmp_path, text, kwargs, needle):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(jg.ParameterError, match=None) as err:
        read_excitation_csv(f, **kwargs)
    assert needle in str(err.value)


# ---- command line -------------------------------------------------------------------------
def _ltca_parser():
    from jaxgear.cli.common import _common

    p = argparse.ArgumentParser(prog="jaxgear")
    add_ltca_command(p.add_subparsers(dest="command", required=True), _common)
    return p


def test_cli_ltca_json_and_files(capsys, tmp_path, paper):
    """JSON in N/um and um equals the library; --out writes a PNG and a CSV that reads back."""
    args = _ltca_parser().parse_args(["ltca", "--train", "C", "--torque", "200", "--json",
                                      "--out", str(tmp_path)])
    assert args.func(args) == 0
    d = json.loads(capsys.readouterr().out)
    assert set(d) == {"kbar_n_per_um", "dbar_um", "kappa_n_per_um", "delta_um", "upsilon_um", "phases_rad",
                      "definition", "face", "stiffness_scale"}
    assert set(d["phases_rad"]) == {"phi", "psi", "theta"}
    assert (d["definition"], d["face"], d["stiffness_scale"]) == ("tangent", "coupled", 1.0)
    ex = L.ltca_excitation(L.paper_gear_pair(1), L.table3_modifications("C")[0], forces(200.0)[0])
    assert d["kbar_n_per_um"] == pytest.approx(float(ex.kbar) / 1e6, rel=1e-12)
    np.testing.assert_allclose(d["upsilon_um"], np.asarray(ex.upsilon) / UM, rtol=1e-12)
    assert (tmp_path / "ltca_mesh1.png").read_bytes()[:4] == b"\x89PNG"
    back = read_excitation_csv(tmp_path / "ltca_mesh1.csv")
    assert float(back.kbar) == pytest.approx(float(ex.kbar), rel=1e-8)
    np.testing.assert_allclose(np.asarray(back.delta), np.asarray(ex.delta), rtol=1e-6)


def test_cli_modifications_override_table3():
    p = _ltca_parser()
    args = p.parse_args(["ltca", "--train", "B", "--lead-crown", "2", "--tip-relief", "3,4"])
    m1, m2 = modifications_from_args(args)
    um = lambda m, f: float(getattr(m, f)) / UM  # noqa: E731
    assert (um(m1, "profile_crown_m"), um(m2, "profile_crown_m")) == pytest.approx((5, 7))  # Table 3
    assert (um(m1, "lead_crown_m"), um(m2, "lead_crown_m")) == pytest.approx((2, 2))        # override
    assert (um(m1, "tip_relief_m"), um(m2, "tip_relief_m")) == pytest.approx((3, 4))


def test_apply_excitation_swaps_both_meshes(paper, train_a200):
    ns = argparse.Namespace(excitation="ltca", train="C", config=None, profile_crown=None,
                            lead_crown=None, tip_relief=None, tip_relief_length=None,
                            tip_relief_shape="linear")
    s = apply_excitation(presets.paper_train("C", 200.0), ns)
    mods = L.table3_modifications("C")
    for j in (1, 2):
        want = L.ltca_excitation(L.paper_gear_pair(j), mods[j - 1], forces(200.0)[j - 1])
        assert float(s.meshes[j - 1].kbar) == pytest.approx(float(want.kbar), rel=1e-9)
    assert ns.ltca_report["definition"] == "tangent" and ns.ltca_report["face"] == "coupled"
    ns.ltca_definition, ns.ltca_face = "secant", "independent"
    s = apply_excitation(presets.paper_train("C", 200.0), ns)
    for j in (1, 2):
        assert float(s.meshes[j - 1].kbar) == pytest.approx(float(paper["C", 200.0, j][1].kbar), rel=1e-9)
    ns.ltca_definition = ns.ltca_face = None
    ns.excitation = "tables"
    assert apply_excitation(train_a200, ns) is train_a200
    ns.lead_crown = (1.0, 1.0)
    with pytest.raises(jg.ParameterError, match="--lead-crown is an option of the tooth contact model"):
        apply_excitation(train_a200, ns)


# ---- bad input -------------------------------------------------------------------------------
@pytest.mark.parametrize("make, needle", [
    (lambda: L.Modifications(profile_crown_m=-1e-6), "profile_crown_m = -1e-06 m"),
    (lambda: L.Modifications(tip_relief_length_m=0.0), "tip_relief_length_m = 0.0 m"),
    (lambda: L.Modifications(tip_relief_shape="cubic"), "tip_relief_shape = 'cubic'"),
    (lambda: L.paper_gear_pair(3), "mesh = 3"),
    (lambda: L.paper_gear_pair(1, tip_radius_m=np.array([0.028, 0.1329])), "tip_radius_m[0]"),
    (lambda: L.paper_gear_pair(1, face_width_m=-0.04), "face_width_m = -0.04 m"),
    (lambda: L.table3_modifications("D"), "train = 'D'"),
    (lambda: solve(L.paper_gear_pair(1), L.Modifications(), -10.0), "force = -10.0 N"),
])
def test_bad_input_names_the_field(make, needle):
    with pytest.raises(jg.ParameterError) as err:
        make()
    assert needle in str(err.value)
