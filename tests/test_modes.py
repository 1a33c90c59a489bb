"""Linearised modal analysis against the paper's numbers and independent methods."""

import equinox as eqx
import numpy as np
import pytest

import jaxgear as jg
from jaxgear.model.mechanics import damping_matrix, inverse_mass, stiffness_matrix


def test_2dof_200nm_matches_paper(train_a200):
    m = jg.modes(train_a200, 2)
    # paper Sec. 2.2: fn1 = 1474 Hz, fn2 = 1930 Hz, shapes [1, 0.98], [1, -0.81]
    np.testing.assert_allclose(np.asarray(m.frequencies_hz), [1474.0, 1930.0], rtol=0.01)
    np.testing.assert_allclose(np.asarray(m.shapes[:, 0]), [1.0, 0.98], atol=0.03)
    np.testing.assert_allclose(np.asarray(m.shapes[:, 1]), [1.0, -0.81], atol=0.03)


def test_2dof_70nm_matches_linear_peaks(train_a70):
    """Sec. 3.1: at 70 Nm the linear ripple peaks fe = fn_i sit near 6980 and 9180 rpm (Ze = 12).

    Those speeds are read off a figure; our modes put them within 1.5%.
    """
    m = jg.modes(train_a70, 2)
    rpm_peaks = np.asarray(m.frequencies_hz) * 60 / 12
    np.testing.assert_allclose(rpm_peaks, [6980.0, 9180.0], rtol=0.015)
    # lower load, softer meshes: both modes below the 200 Nm ones
    assert np.all(np.asarray(m.frequencies_hz) < np.asarray(jg.modes(jg.paper_train("A", 200.0)).frequencies_hz))


def test_3dof_transient_driveline_mode_and_damping():
    s = jg.paper_train("A", 200.0, damping="transient")
    m = jg.modes(s, 3)
    f = np.asarray(m.frequencies_hz)
    # Sec. 4: "damping ratios for all three modes within 1-2%"
    z = np.asarray(m.damping_ratios)
    assert np.all((z > 0.01) & (z < 0.02)), z
    # closed form of Rayleigh damping: zeta = alpha / (2 w) + beta w / 2
    w = 2 * np.pi * f
    np.testing.assert_allclose(z, 10.0 / (2 * w) + 28e-7 * w / 2, rtol=1e-10)
    # the driveline mode is the preset's input (kt is solved so that fd = 45 Hz): check the
    # stiffness that comes out against the paper's, 168 kN m/rad (printed "16.8 kN/rad", a
    # decade off: docs/model.md 7); these inertias give 170.0 kN m/rad
    assert float(s.kt) == pytest.approx(168e3, rel=0.015)


def test_printed_kt_gives_14hz():
    """docs/model.md 7: the paper's printed 16.8 kN m/rad would put fd at 14.2 Hz."""
    s = eqx.tree_at(lambda s: s.kt, jg.paper_train("A", 200.0), 16.8e3)
    assert float(jg.modes(s, 3).frequencies_hz[0]) == pytest.approx(14.2, abs=0.1)


@pytest.mark.parametrize("dof", [2, 3])
def test_damping_against_state_space_eigenvalues(train_a200, dof):
    """Modal damping ratios equal -Re(lambda)/|lambda| of the damped state matrix (numpy eig)."""
    a = np.asarray(inverse_mass(train_a200, dof))
    k = np.asarray(stiffness_matrix(train_a200, dof))
    c = np.asarray(damping_matrix(train_a200, dof))
    n = dof
    state = np.block([[np.zeros((n, n)), np.eye(n)], [-a @ k, -a @ c]])
    lam = np.linalg.eigvals(state)
    lam = lam[np.imag(lam) > 0]
    lam = lam[np.argsort(np.abs(lam))]
    m = jg.modes(train_a200, dof)
    np.testing.assert_allclose(-np.real(lam) / np.abs(lam), np.asarray(m.damping_ratios), rtol=1e-8)
    np.testing.assert_allclose(np.abs(lam) / (2 * np.pi), np.asarray(m.frequencies_hz), rtol=1e-8)


def test_3dof_gear_modes_tend_to_2dof_as_kt_vanishes(train_a200):
    """Limit: with a soft driveline the 3-DOF gear modes are the 2-DOF ones (Sec. 2)."""
    soft = eqx.tree_at(lambda s: s.kt, train_a200, 1e-3)
    f3 = np.asarray(jg.modes(soft, 3).frequencies_hz)
    f2 = np.asarray(jg.modes(train_a200, 2).frequencies_hz)
    np.testing.assert_allclose(f3[1:], f2, rtol=1e-6)
    assert f3[0] < 1e-2


def test_single_mesh_closed_form(train_a200):
    """With mesh 2 made rigid, mode 1 is the single-mesh frequency sqrt(k1 (r1^2/I1 + r2^2/I23))."""
    s = eqx.tree_at(lambda s: s.meshes[1].kbar, train_a200, 1e16)
    f = float(jg.modes(s, 2).frequencies_hz[0])
    r1, r2, r3, r4 = np.asarray(s.radii)
    i1, i23, i4 = 0.012, 0.129, 0.1
    # g3-g4 rigid: countershaft and output act as one inertia I23 + I4 (r3/r4)^2
    ieq = i23 + i4 * (r3 / r4) ** 2
    k1 = float(s.kbar[0])
    expect = np.sqrt(k1 * (r1 ** 2 / i1 + r2 ** 2 / ieq)) / (2 * np.pi)
    assert f == pytest.approx(expect, rel=1e-6)


def test_modes_are_numpy_and_stay_differentiable(train_a200):
    """Concrete calls return float64 numpy fields; under jit and grad the same function is
    traced (the frequencies agree, the derivative matches central differences)."""
    import jax

    m = jg.modes(train_a200, 2)
    for f in ("frequencies_hz", "shapes", "damping_ratios", "body_shapes"):
        a = getattr(m, f)
        assert isinstance(a, np.ndarray) and a.dtype == np.float64, f
    jitted = jax.jit(lambda s: jg.modes(s, 2).frequencies_hz)(train_a200)
    np.testing.assert_allclose(np.asarray(jitted), m.frequencies_hz, rtol=1e-12)

    def f1(i1):
        return jg.modes(eqx.tree_at(lambda s: s.I1, train_a200, i1), 2).frequencies_hz[0]

    i0, h = float(train_a200.I1), 1e-3 * float(train_a200.I1)
    fd = (f1(i0 + h) - f1(i0 - h)) / (2 * h)
    assert float(jax.grad(f1)(i0)) == pytest.approx(float(fd), rel=1e-5)
