"""Grazing of periodic orbits (jaxgear.analysis.periodic.continuation): the speed where an
orbit first touches a backlash boundary, on the single-mesh oscillator with a harmonic TE,
against the closed form of its linear response (docs/model.md 10)."""

import numpy as np
import pytest

import jaxgear as jg
from jaxgear.examples import example_toml
from jaxgear.io.config_files import parse_config

TE = 1.0e-6                     # m, amplitude of the single TE harmonic
INERTIAS = (0.012, 0.15)        # kg m^2 (single-stage.toml)
RADII = (0.028775, 0.117979)    # m, base radii
KBAR, ALPHA, BETA, TORQUE, Z = 668e6, 479.0, 1.4e-7, 200.0, 20


def oscillator():
    """single-stage.toml with one TE harmonic of TE m, no ripple and Ze = Z (one mesh period
    is the fundamental period)."""
    text = example_toml("single-stage")
    text = text.replace("delta = [0.20e-6, 0.02e-6, 0.04e-6]", f"delta = [{TE!r}, 0.0, 0.0]")
    text = text.replace("psi = [-2.90, 3.04, -2.37]", "psi = [0.0, 0.0, 0.0]").replace("ze = 12.0", f"ze = {Z}.0")
    assert f"delta = [{TE!r}" in text and f"ze = {Z}.0" in text
    return parse_config(text)


def relative_amplitude(rpm):
    """|Y|, the amplitude of y = q - e in contact: the relative coordinate of the pair,
    m_e y'' + (alpha m_e + c) y' + kbar (y - b) = Fbar - m_e e'' - alpha m_e e',
    m_e = 1 / (r1^2 / I1 + r2^2 / I2), c = beta kbar, e = TE cos(Z w1 t)."""
    m = 1.0 / (RADII[0] ** 2 / INERTIAS[0] + RADII[1] ** 2 / INERTIAS[1])
    w = Z * 2 * np.pi * np.asarray(rpm, float) / 60.0
    c = BETA * KBAR
    return m * TE * w * np.hypot(w, ALPHA) / np.hypot(KBAR - m * w ** 2, (ALPHA * m + c) * w)


def grazing_rpm():
    """The speed below resonance where the swing of y reaches its mean past the backlash:
    |Y| = Fbar / kbar, Fbar = T / r1 (bisection of the closed form)."""
    target = TORQUE / RADII[0] / KBAR
    lo, hi = 3000.0, 4900.0
    assert relative_amplitude(lo) < target < relative_amplitude(hi)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if relative_amplitude(mid) < target else (lo, mid)
    return 0.5 * (lo + hi)


@pytest.fixture(scope="module")
def branch():
    system = oscillator()
    problem = jg.shooting(system, jg.make_model("nti", "exact"), steps_per_cycle=128)
    g = grazing_rpm()
    return problem, g, jg.continue_orbits(problem, 0.97 * g, 1.01 * g)


def test_in_contact_the_orbit_is_the_linear_response(branch):
    """Below the grazing the orbit never leaves the drive flank: its q - e swings by the
    closed form's |Y| about b + Fbar / kbar (RK4 at 128 steps per mesh cycle: 1e-7)."""
    problem, g, br = branch
    i = 0
    d = np.asarray(problem.relative_deflections(br.u[i], br.values[i]))[:, 0]
    b = float(oscillator().half_backlash[0])
    spectrum = np.fft.rfft(d) / d.size
    assert 2 * abs(spectrum[1]) == pytest.approx(relative_amplitude(br.values[i]), rel=1e-6)
    assert np.all(np.abs(spectrum[2:]) < 1e-9 * abs(spectrum[1]))         # linear: one harmonic
    assert d.mean() == pytest.approx(b + TORQUE / RADII[0] / KBAR, rel=1e-6)


def test_the_grazing_is_located_at_the_closed_forms_speed(branch):
    """The continuation names one grazing of m1's drive flank (the lowest q - e reaching b)
    and places it within 1e-6 of the closed form's speed (measured 4.3e-7). It goes on
    through it: past the grazing the separating orbit softens, and the branch folds back
    about 1 rpm higher (measured 4771.9 against 4770.8 rpm), unstable from there on."""
    problem, g, br = branch
    graze = [b for b in br.bifurcations if b.kind == "grazing"]
    assert [(b.mesh, b.flank, b.extreme) for b in graze] == [("m1", "drive", "min")]
    assert graze[0].value == pytest.approx(g, rel=1e-6)
    assert abs(graze[0].test) < 1e-12                                   # m: on the boundary
    folds = br.folds()
    assert len(folds) == 1 and g < folds[0].value < 1.001 * g
    k = folds[0].index
    assert np.all(br.stable[:k + 1]) and not np.any(br.stable[k + 1:])
    assert br.values[-1] < br.values[0] and br.end == "range"           # back down, unstable


def test_multipliers_come_from_the_factors_past_the_products_resolution():
    """A product of 41 factors J_i = S_(i+1) D_i S_i^-1 (random well-conditioned S, diagonal
    D) has the multipliers prod_i D_i exactly: 1e30, -1, 0.5 and 1e-20. From the product the
    eigenvalues carry errors of 1e-16 |mu|max = 1e14 and lose all but the largest; from the
    factors (the block-cyclic lift) each is found to 1e-12."""
    from jaxgear.analysis.periodic.orbit import _sorted_multipliers, monodromy_matrix

    rng = np.random.default_rng(7)
    m, want = 41, np.array([1e30, -1.0, 0.5, 1e-20])
    s = [np.eye(4) + 0.3 * rng.standard_normal((4, 4)) for _ in range(m)]
    root = np.abs(want) ** (1.0 / m)
    blocks = np.array([s[(i + 1) % m] @ np.diag(root * np.where((want < 0) & (i == 0), -1.0, 1.0))
                       @ np.linalg.inv(s[i]) for i in range(m)])
    naive = np.sort(np.abs(np.linalg.eigvals(monodromy_matrix(blocks))))
    assert naive[0] > 1e6                           # the product's eigenvalues: rounding only
    mu = _sorted_multipliers(blocks)
    np.testing.assert_allclose(mu.real, want, rtol=1e-12)
    assert np.all(np.abs(mu.imag) < 1e-12 * np.abs(want))
