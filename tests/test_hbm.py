"""Harmonic balance (AFT) against independent methods: the linear frequency-domain
response and time marching with the sweep's RK4 (jaxgear.analysis.hbm)."""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear._errors import ParameterError, SolverError
from jaxgear.analysis import hbm
from jaxgear.analysis.linear import linear_response
from jaxgear.examples import example_train
from jaxgear.model.equations import mesh_forces, prepare


def _min_relative(problem, u, lam):
    """min over the period of q_j - e_j (m) per mesh, from the HBM samples."""
    import jax

    from jaxgear.model.equations import excitation

    t, y, _ = problem.samples_at(u, lam)
    system, w1, _ = problem.at(lam)
    train, form = prepare(problem.model, system)
    exc = jax.vmap(lambda tt: excitation(problem.model, train, tt, w1))(t)
    ms = jax.vmap(lambda yy, e: mesh_forces(problem.model, form, yy, e))(y, exc)
    return np.asarray(ms.relative).min(0)


def test_base_indices_and_default_set():
    system = jg.paper_train("A", 200.0, ripple=0.3)
    assert hbm.base_indices(system) == (246, (410, 165))
    k = hbm.combination_harmonics(system, ripple_harmonics=2, order=2)
    assert k == tuple(sorted(set(k))) and 0 not in k
    # forcing harmonics (ripple 1, mesh-table harmonics 1-3) and combination tones
    for idx in (246, 410, 820, 1230, 165, 330, 495, 492, 246 + 410, 410 - 246, 2 * 246 - 165 - 410):
        assert abs(idx) in k
    assert 3 * 246 not in k
    # no ripple: its tones are left out unless asked for
    quiet = jg.paper_train("A", 200.0)
    assert 246 not in hbm.combination_harmonics(quiet)
    assert 246 in hbm.combination_harmonics(quiet, skip_silent=False)


def test_linear_limit_equals_frequency_domain():
    """Small ripple, 4000 rpm, every mesh in contact: NTI is linear; HBM = linear response.
    A linear train answers at its forcing harmonics only, so the balance on the forcing set
    (ripple 1, mesh-table harmonics 1-3: no combination tones) must give it exactly."""
    system = jg.paper_train("A", 200.0, ripple=0.02)
    model = jg.make_model("nti", "exact")
    forcing = hbm.combination_harmonics(system, ripple_harmonics=1, order=0)
    assert forcing == (165, 246, 330, 410, 495, 820, 1230)
    p = hbm.harmonic_balance(system, model, harmonics=forcing)
    lam = 4000.0
    u0 = p.from_state(jg.static_equilibrium(model, system), lam)
    u, info = hbm.solve_hbm(p, lam, u0)
    assert info.iterations <= 3 and info.residual_norms[-1] <= 1e-9
    lin = linear_response(system, lam)
    np.testing.assert_allclose(np.asarray(p.rms(u, lam)), np.asarray(lin.rms()), rtol=1e-6)
    # the orbit sample by sample, and every mesh stays in contact
    t, _, z = p.samples_at(u, lam)
    np.testing.assert_allclose(np.asarray(z), np.asarray(lin(t)), rtol=0, atol=1e-6 * float(np.max(lin.rms())))
    assert np.all(_min_relative(p, u, lam) > np.asarray(system.half_backlash))
    # d F / d lam (forward mode) against a central difference
    r, fu, fl = p.linearise(u, jnp.asarray(lam))
    d = 0.5
    fd = (p.residual(u, lam + d) - p.residual(u, lam - d)) / (2 * d)
    np.testing.assert_allclose(np.asarray(fl), np.asarray(fd), rtol=1e-5, atol=1e-6 * float(jnp.max(jnp.abs(fl))))
    assert fu.shape == (p.size, p.size)


@pytest.fixture(scope="module")
def fig2():
    """Fig. 2 case at 6500 rpm: lower branch from static equilibrium, upper branch by a
    down sweep from 7800 rpm (continuation in whole fundamental periods)."""
    system = jg.paper_train("A", 200.0, ripple=0.3, ze=12.0)
    model = jg.make_model("nti", "exact")
    p = hbm.harmonic_balance(system, model, ripple_harmonics=2, order=2)
    lam = 6500.0
    # every march is two periods (one compiled program): the lower branch is settled after one
    # (|mu| < 1e-10 over 20.5 rev)
    y_low, _ = hbm.march(p, jg.static_equilibrium(model, system), lam, 2)
    y_up = np.asarray(jg.static_equilibrium(model, system))
    for rpm in np.arange(7800.0, lam - 1, -100.0):
        y_up, _ = hbm.march(p, y_up, rpm, 2)
    return system, model, lam, y_low, y_up


#: Regression values of this commit, not physics: q1, q2 rms (m) of the
#: balanced Fig. 2 orbits at 6500 rpm, set (2, 2). They pin today's numbers at 1e-6 relative
#: beside the 1% comparison with marching, so that a change of several times cannot pass.
FIG2_RMS_PINS = {"lower": [3.200028551791363e-06, 1.871523254046607e-06],
                 "upper": [1.7696509962255205e-05, 6.7914193615658436e-06]}


@pytest.mark.parametrize("branch", ["lower", "upper"])
def test_fig2_against_marching(fig2, branch):
    system, model, lam, y_low, y_up = fig2
    p = hbm.harmonic_balance(system, model, ripple_harmonics=2, order=2)
    y0 = y_low if branch == "lower" else y_up
    y1, marched = hbm.march(p, y0, lam, 2)                  # rms over the second whole period
    assert np.max(np.abs(y1 - y0)) < 1e-6 * np.max(np.abs(y0[:2]))   # steady: periodic
    u, info = hbm.solve_hbm(p, lam, p.from_state(y0, lam))
    assert info.residual_norms[-1] <= 1e-9 and info.iterations <= 10
    rms = np.asarray(p.rms(u, lam))
    np.testing.assert_allclose(rms[0], marched[0], rtol=0.01)
    np.testing.assert_allclose(np.asarray(p.state(u, lam))[:2], y0[:2], rtol=0, atol=0.02 * marched[0] * 3)
    np.testing.assert_allclose(rms[:2], FIG2_RMS_PINS[branch], rtol=1e-6)      # regression pin
    sep = _min_relative(p, u, lam) < np.asarray(system.half_backlash)
    if branch == "lower":
        assert not sep.any()
    else:   # impacting: tooth separation on mesh 1 only, amplitude well above the lower branch
        assert sep[0] and not sep[1]
        _, low = hbm.march(p, y_low, lam, 1)
        assert rms[0] > 3 * low[0]


def test_fig2_upper_branch_harmonic_convergence(fig2):
    """The impacting orbit: the rms settles to 1% within the ladder (measured: the set
    (2, 2), 34 harmonics, is within 0.1% on q1 and 0.9% on q2 of (4, 2))."""
    system, model, lam, _, y_up = fig2
    conv = hbm.harmonic_convergence(system, model, lam, y_up, levels=((1, 1), (2, 2), (4, 2)), rtol=0.01)
    assert conv.converged_level is not None
    assert conv.harmonics_needed == conv.counts[conv.converged_level - 1]
    assert conv.counts == sorted(conv.counts)
    # the smallest set (forcing harmonics and first tones) is off by several per cent
    first, last = conv.rms[0][0], conv.rms[-1][0]
    assert abs(first / last - 1) > 0.01


#: Regression values of this commit (not physics): the rms (m, rad) of the single-stage orbits
#: at 4900 rpm, in contact and impacting, pinned at 1e-6 beside the 1% comparison with marching.
SINGLE_MESH_RMS_PINS = {False: [2.6172681103539103e-06], True: [1.0969999232182489e-05]}


def test_single_mesh_te_against_marching():
    """Single-stage example (one mesh, no ripple): TE excitation from its own tables under
    NTV near the mesh resonance (1655 Hz at 4965 rpm), and with an added unloaded TE large
    enough to open the mesh (impacting)."""
    base = example_train("single-stage")
    model = jg.make_model("ntv", "exact")
    lam = 4900.0
    big = eqx.tree_at(lambda s: s.meshes[0].excitation.upsilon, base, jnp.array([2.0e-6, 0.0, 0.0]))
    for system, opens in ((base, False), (big, True)):
        p = hbm.harmonic_balance(system, model, order=4, steps_per_cycle=64)
        assert p.harmonics == (5, 10, 15, 20)            # mesh order 20 over the fundamental 4
        y, marched = hbm.march(p, jg.static_equilibrium(model, system), lam, 41)   # rms over the 41st
        u, info = hbm.solve_hbm(p, lam, p.from_state(y, lam))
        np.testing.assert_allclose(np.asarray(p.rms(u, lam)), marched, rtol=0.01)
        assert (_min_relative(p, u, lam)[0] < float(system.meshes[0].half_backlash)) == opens
        np.testing.assert_allclose(np.asarray(p.rms(u, lam)), SINGLE_MESH_RMS_PINS[opens], rtol=1e-6)


def test_solver_error_when_not_converged():
    system = jg.paper_train("A", 200.0, ripple=0.3)
    model = jg.make_model("nti", "exact")
    p = hbm.harmonic_balance(system, model, harmonics=(246,))
    u0 = p.from_state(jg.static_equilibrium(model, system), 6500.0)
    with pytest.raises(SolverError, match=r"rpm = 6500.0: no convergence in 3 Newton.*last residual"):
        hbm.solve_hbm(p, 6500.0, u0, tol=1e-30, max_iter=3)      # below round-off
    # every mesh inside its backlash (mean zero): no stiffness, singular Jacobian
    with pytest.raises(SolverError, match="rpm = 6500.0: singular Jacobian"):
        hbm.solve_hbm(p, 6500.0, jnp.zeros(p.size))


@pytest.mark.parametrize("harmonics, text", [
    ((), r"harmonics = \(\): the harmonic set is empty"),
    ((246, 2.5), r"harmonics\[1\] = 2.5"),
    ((-3,), r"harmonics\[0\] = -3"),
    ((0, 5), r"harmonics\[0\] = 0"),
    ((True,), r"harmonics\[0\] = True"),
    (("a",), r"harmonics\[0\] = 'a'"),
])
def test_bad_harmonics(harmonics, text):
    system = jg.paper_train("A", 200.0)
    with pytest.raises(ParameterError, match=text):
        hbm.harmonic_balance(system, jg.make_model("nti"), harmonics=harmonics)


def test_bad_other_inputs():
    system = jg.paper_train("A", 200.0)
    model = jg.make_model("nti")
    with pytest.raises(ParameterError, match="samples = 64"):
        hbm.harmonic_balance(system, model, harmonics=(246,), samples=64)
    with pytest.raises(ParameterError, match="order = -1"):
        hbm.combination_harmonics(system, order=-1)
    with pytest.raises(ParameterError, match="ripple_harmonics = 1.5"):
        hbm.combination_harmonics(system, ripple_harmonics=1.5)
    p = hbm.harmonic_balance(system, model, harmonics=(246,))
    with pytest.raises(ParameterError, match="u0: need shape"):
        hbm.solve_hbm(p, 4000.0, jnp.zeros(3))
    with pytest.raises(ParameterError, match="rpm"):
        hbm.solve_hbm(p, -1.0, jnp.zeros(p.size))


def test_torus_linear_limit_and_upper_branch(fig2):
    """The torus balance (one base frequency per source) equals the linear response in
    the linear limit, and the 1-D balance on the impacting Fig. 2 orbit (same lattice
    mapped onto harmonics of the fundamental)."""
    lin_sys = jg.paper_train("A", 200.0, ripple=0.02)
    model = jg.make_model("nti", "exact")
    pt = hbm.torus_balance(lin_sys, model, ripple_harmonics=1, order=1, oversample=4)
    assert pt.grid == (4, 16, 16)
    u, info = hbm.solve_hbm(pt, 4000.0, pt.from_state(jg.static_equilibrium(model, lin_sys), 4000.0))
    np.testing.assert_allclose(np.asarray(pt.rms(u, 4000.0)), np.asarray(linear_response(lin_sys, 4000.0).rms()),
                               rtol=1e-6)
    system, model, lam, _, y_up = fig2
    p1 = hbm.harmonic_balance(system, model, ripple_harmonics=2, order=2)
    pt = hbm.torus_balance(system, model, ripple_harmonics=2, order=2, grid=(32, 16, 16))
    assert sorted({abs(i) for i in pt.indices}) == list(p1.harmonics)
    u1, _ = hbm.solve_hbm(p1, lam, p1.from_state(y_up, lam))
    ut, _ = hbm.solve_hbm(pt, lam, pt.from_state(y_up, lam))
    np.testing.assert_allclose(np.asarray(pt.rms(ut, lam)), np.asarray(p1.rms(u1, lam)), rtol=0.01)
    np.testing.assert_allclose(np.asarray(pt.state(ut, lam)[:2]), np.asarray(p1.state(u1, lam)[:2]), rtol=0.01)


def test_torus_bad_lattice():
    system = jg.paper_train("A", 200.0)
    model = jg.make_model("nti")
    with pytest.raises(ParameterError, match=r"lattice = \(\): the harmonic lattice is empty"):
        hbm.torus_balance(system, model, lattice=())
    with pytest.raises(ParameterError, match=r"lattice\[0\] = \(1, 0\): each multi-index must be 3 integers"):
        hbm.torus_balance(system, model, lattice=[(1, 0)])
    with pytest.raises(ParameterError, match=r"lattice\[1\] = \(0, 0, 0\): the zero index"):
        hbm.torus_balance(system, model, lattice=[(1, 0, 0), (0, 0, 0)])
    with pytest.raises(ParameterError, match=r"lattice\[0\] = \(0.5, 0, 0\)"):
        hbm.torus_balance(system, model, lattice=[(0.5, 0, 0)])
    with pytest.raises(ParameterError, match="grid = "):
        hbm.torus_balance(system, model, lattice=[(4, 0, 0)], grid=(4, 1, 1))
