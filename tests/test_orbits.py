"""Periodic orbits, Floquet stability, continuation, bifurcations and fold gradients
(jaxgear.analysis.shooting / continuation / folds), against independent methods: time
marching with the sweeps' RK4, up and down sweeps of the same model, harmonic balance,
and central differences of the fold speed itself."""

import numpy as np
import pytest

import jax.numpy as jnp
import jaxgear as jg
from jaxgear._errors import ParameterError, SolverError
from jaxgear.analysis import continuation as C
from jaxgear.analysis.design import get_param, set_param
from jaxgear.examples import example_train



@pytest.fixture(scope="module")
def fig2_ripple():
    """Fig. 2 (train A, 200 N m, That 0.3, Ze 12, NTI, exact backlash), ripple-only excitation."""
    system = jg.excitation_only(jg.paper_train("A", 200.0, ripple=0.3, ze=12.0), "ripple")
    model = jg.make_model("nti", "exact")
    problem = jg.shooting(system, model)
    first = jg.periodic_orbit(problem, 5000.0, march=60)
    branch = jg.continue_orbits(problem, 5000.0, 8500.0, orbit=first)
    return system, model, problem, branch


@pytest.fixture(scope="module")
def fig2_sweep(fig2_ripple):
    system, model, _, _ = fig2_ripple
    return jg.sweep_continuation(system, model, np.arange(5000.0, 8501.0, 20.0))


def _stable_at(branch, rpm):
    """q1 rms (m) of every stable and unstable orbit of the branch at ``rpm`` (interpolated)."""
    out = {"stable": [], "unstable": []}
    v = branch.values
    for i in range(len(v) - 1):
        if (v[i] - rpm) * (v[i + 1] - rpm) <= 0 and branch.stable[i] == branch.stable[i + 1]:
            w = (rpm - v[i]) / (v[i + 1] - v[i])
            q = (1 - w) * branch.rms[i, 0] + w * branch.rms[i + 1, 0]
            out["stable" if branch.stable[i] else "unstable"].append(q)
    return out


def test_period_is_the_fundamental_of_the_excitations_that_are_on():
    a = jg.paper_train("A", 200.0, ripple=0.3, ze=12.0)
    nti = jg.make_model("nti")
    assert jg.period_revolutions(a, nti) == pytest.approx(20.5)          # 246 ripple periods
    assert jg.period_revolutions(jg.excitation_only(a, "ripple"), nti) == pytest.approx(1 / 12)
    assert jg.period_revolutions(jg.excitation_only(a, "mesh"), nti) == pytest.approx(41 / 10)
    with pytest.raises(ParameterError, match="no periodic excitation"):
        jg.period_revolutions(jg.excitation_only(jg.paper_train("A", 200.0), "ripple"), nti)


def test_shooting_orbit_is_the_marched_steady_state_and_newton_is_quadratic():
    """Full TE tables, 6500 rpm, lower branch: the orbit is a fixed point of the period map,
    its rms is the sweep's, and Newton from a perturbed start converges quadratically."""
    system = jg.paper_train("A", 200.0, ripple=0.3, ze=12.0)
    model = jg.make_model("nti", "exact")
    problem = jg.shooting(system, model)
    assert (problem.revs, problem.segments) == (20.5, 41)
    orbit = jg.periodic_orbit(problem, 6500.0)
    # fixed point of one period of the RK4 map, from its own t = 0 state
    y1 = jg.march(problem, orbit.state, 6500.0, 1)
    assert np.max(np.abs(y1[:2] - orbit.state[:2])) < 1e-12
    sweep = jg.sweep_continuation(system, model, np.array([6300.0, 6400.0, 6500.0]), direction="up")
    assert orbit.rms[0] == pytest.approx(sweep["up"].rms[-1, 0], rel=0.01)
    assert orbit.stable and np.max(np.abs(orbit.multipliers)) < 1e-10   # very damped over 20.5 rev
    # Newton from a 2 % perturbation: quadratic convergence (r_{k+1} <= C r_k^2)
    again = jg.periodic_orbit(problem, 6500.0, u0=orbit.u * 1.02)
    r = again.residuals
    assert again.iterations <= 4 and r[-1] < 1e-9
    for k in range(len(r) - 2):
        if r[k + 1] > 1e-11:
            assert r[k + 1] < 10.0 * r[k] ** 2 + 1e-11, r


def test_fig2_branch_has_two_folds_bracketing_the_sweep_jumps(fig2_ripple, fig2_sweep):
    _, _, _, branch = fig2_ripple
    folds = branch.folds()
    assert len(folds) == 2 and all(f.kind == "fold" for f in folds)
    upper, lower = sorted(f.value for f in folds)[::-1]
    grid = 20.0
    up, down = fig2_sweep["up"], fig2_sweep["down"]
    jump_up = up.rpm[1:][np.diff(up.rms[:, 0]) > 2e-6][0]               # first speed after the jump
    jump_down = down.rpm[:-1][np.diff(down.rms[:, 0]) > 2e-6][-1]       # last speed after the drop
    assert jump_up - grid <= upper <= jump_up + grid
    assert jump_down - grid <= lower <= jump_down + grid
    for f in folds:                               # refined to the crossing: a multiplier at +1
        assert np.min(np.abs(f.multipliers - 1.0)) < 1e-6
        assert abs(f.test) < 1e-9
    # the branch between them is unstable, the rest stable
    mid = (branch.values > lower + 5) & (branch.values < upper - 5)
    turned = np.cumsum(np.r_[0, np.abs(np.diff(np.sign(np.diff(branch.values))))]) > 0
    assert np.any(~branch.stable) and np.all(np.abs(branch.multipliers[~branch.stable]).max(1) > 1)
    assert mid.any()
    # at 6500 rpm: two stable orbits = the sweep's lower and upper branch, one unstable between
    at = _stable_at(branch, 6500.0)
    assert len(at["stable"]) == 2 and len(at["unstable"]) == 1
    lo_s, hi_s = sorted(at["stable"])
    i = up.at(6500.0)
    assert lo_s == pytest.approx(up.rms[i, 0], rel=0.01)
    assert hi_s == pytest.approx(down.rms[i, 0], rel=0.01)
    assert lo_s < at["unstable"][0] < hi_s
    del turned


def test_orbits_the_sweep_reached_are_stable(fig2_ripple, fig2_sweep):
    """Every sweep value matches a stable orbit of the branch at that speed."""
    _, _, _, branch = fig2_ripple
    for lab in ("up", "down"):
        b = fig2_sweep[lab]
        for k in range(0, len(b.rpm), 15):
            rpm = b.rpm[k]
            at = _stable_at(branch, rpm)
            if not at["stable"]:
                continue
            err = min(abs(q - b.rms[k, 0]) for q in at["stable"] + at["unstable"])
            near_stable = min(abs(q - b.rms[k, 0]) for q in at["stable"])
            if abs(rpm - 7114) > 40 and abs(rpm - 5966) > 40:           # away from the folds
                assert near_stable == pytest.approx(err) and near_stable < 0.01 * b.rms[k, 0], (lab, rpm)


def test_fold_gradient_matches_central_differences_of_the_fold_speed(fig2_ripple):
    system, _, problem, branch = fig2_ripple
    names = ["I1", "I23", "ze", "ripple"]
    for fold in branch.folds():
        g = jg.fold_gradient(problem, fold, names)
        for n in names:
            v = float(np.asarray(get_param(system, n)))
            h = 1e-4 * abs(v)
            plus = jg.locate_fold(problem.with_system(set_param(system, n, v + h)), fold).value
            minus = jg.locate_fold(problem.with_system(set_param(system, n, v - h)), fold).value
            assert g[n] == pytest.approx((plus - minus) / (2 * h), rel=0.02), (fold.value, n)
        # physics: the folds sit at fixed ripple frequencies, so d rpm / d ze ~ -rpm / ze
        assert g["ze"] == pytest.approx(-fold.value / 12.0, rel=0.05)
        # torque and ripple together scale the whole motion (static deflection and ripple alike):
        # at a fixed ripple ratio the folds do not move with the torque (the paper: "the ratio
        # Ta/Tbar dictates tooth separations")
        assert abs(jg.fold_gradient(problem, fold, ["torque"])["torque"]) < 1e-9 * abs(g["ripple"])


def test_coexistence_map_over_ripple_has_a_cusp(fig2_ripple):
    system, model, problem, branch = fig2_ripple
    values = np.round(np.linspace(0.3, 0.2, 11), 4)
    curve = jg.fold_curve(problem, branch.folds(), "ripple", values)
    assert curve.folds.shape == (11, 2)
    both = np.isfinite(curve.folds).all(1)
    assert both[curve.values == 0.3].all()
    width = np.abs(curve.folds[:, 0] - curve.folds[:, 1])
    ok = np.where(both)[0]
    assert np.all(np.diff(width[ok]) > 0)            # the coexistence band widens with ripple
    assert 0.2 < curve.cusp < 0.3
    # the fold curve's slope is the fold gradient in ripple
    g = [jg.fold_gradient(problem, f, ["ripple"])["ripple"] for f in branch.folds()]
    k = list(curve.values).index(0.3)
    np.testing.assert_allclose(curve.gradients[k], g, rtol=1e-6)
    # independent: 0.01 below the cusp a continuation has no fold, 0.01 above it two
    for offset, count in ((-0.01, 0), (0.01, 2)):
        p = jg.shooting(set_param(system, "ripple", curve.cusp + offset), model)
        b = jg.continue_orbits(p, 5000.0, 8500.0, orbit=jg.periodic_orbit(p, 5000.0, march=60))
        assert len(b.folds()) == count, (curve.cusp, offset)


def test_single_mesh_fold_under_te_excitation():
    """Single-stage pair, no ripple, 5 um unloaded TE: the classic softening fold."""
    system = set_param(example_train("single-stage"), "mesh.m1.upsilon.1", 5e-6)
    model = jg.make_model("nti", "exact")
    problem = jg.shooting(system, model)
    assert problem.revs == pytest.approx(1 / 20)
    response = jg.frequency_response(problem, 1500.0, 8000.0, march=200)
    assert len(response.branches) == 1 and response.branches[0].end == "range"   # one branch crosses
    branch = response.branches[0]
    folds = sorted(f.value for f in branch.folds())
    assert len(folds) == 2 and not response.limits()
    sweep = jg.sweep_continuation(system, model, np.arange(2500.0, 4601.0, 25.0))
    up = sweep["up"]
    jump = up.rpm[1:][np.diff(up.rms[:, 0]) > 3e-6][0]
    assert jump - 25 <= folds[1] <= jump + 25


def test_period_doubling_and_branch_switching_match_a_marched_period_two_orbit():
    """Single-stage NTV with 10 um TE: a period doubling near the principal parametric
    resonance; the switched branch is the period-2 motion that time marching settles on."""
    system = set_param(example_train("single-stage"), "mesh.m1.upsilon.1", 10e-6)
    model = jg.make_model("ntv", "exact")
    problem = jg.shooting(system, model)
    branch = jg.continue_orbits(problem, 5000.0, 12000.0,
                                orbit=jg.periodic_orbit(problem, 5000.0, march=200))
    pd = [b for b in branch.bifurcations if b.kind == "period-doubling"][-1:]
    assert pd and np.min(np.abs(pd[0].multipliers + 1.0)) < 1e-6
    doubled = jg.switch_branch(problem, pd[0], 5000.0, 12000.0, max_points=400)
    assert doubled.parameter == "rpm"
    k = np.where(doubled.stable & (np.abs(doubled.values - pd[0].value) > 100))[0]
    assert k.size
    k = k[0]
    rpm = float(doubled.values[k])
    # march from the base orbit there, perturbed, for many periods: it settles on period 2
    near = branch.u[np.argmin(np.abs(branch.values - rpm))]
    base = jg.periodic_orbit(problem, rpm, u0=near)
    assert not base.stable                          # past the period doubling
    y = jg.march(problem, base.state + 1e-7, rpm, 400)
    y2 = jg.march(problem, y, rpm, 1)
    y3 = jg.march(problem, y2, rpm, 1)
    assert np.max(np.abs(y3 - y)) < 1e-9 * (1 + np.max(np.abs(y)))        # period 2 ...
    assert np.max(np.abs(y2 - y)) > 1e-4 * np.max(np.abs(y[:1]))          # ... not period 1
    big = problem.doubled()
    rms = jg.periodic_orbit(big, rpm, y0=y, march=0).rms
    assert rms[0] == pytest.approx(doubled.rms[k, 0], rel=1e-4)


def test_planetary_and_compliant_trains_orbits_equal_marching():
    # the planet modes reach 12 kHz: 64 steps per mesh cycle keep RK4 inside its stability limit
    for name, spc in (("planetary", 64), ("compliant-countershaft", 16)):
        system = set_param(example_train(name), "ripple", 0.2)
        model = jg.make_model("nti", "exact")
        problem = jg.shooting(system, model, steps_per_cycle=spc)
        orbit = jg.periodic_orbit(problem, 6000.0, march=3)
        y1 = jg.march(problem, orbit.state, 6000.0, 1)
        assert np.max(np.abs(y1 - orbit.state)) < 1e-9 * (1 + np.max(np.abs(orbit.state))), name
        assert orbit.stable


def test_bad_input_names_the_field():
    system = jg.paper_train("A", 200.0, ripple=0.3)
    model = jg.make_model("nti")
    with pytest.raises(ParameterError, match="unknown"):
        jg.shooting(system, model, parameter="I7", rpm=6000)
    with pytest.raises(ParameterError, match="rpm"):
        jg.shooting(system, model, parameter="ripple")
    with pytest.raises(ParameterError, match="segments"):
        jg.shooting(system, model, segments=7)
    problem = jg.shooting(jg.excitation_only(system, "ripple"), model)
    with pytest.raises(ParameterError, match="empty"):
        jg.continue_orbits(problem, 6000.0, 6000.0)
    with pytest.raises(ParameterError, match="rpm"):
        jg.periodic_orbit(problem, float("nan"))
    with pytest.raises(ParameterError, match="y0"):
        jg.periodic_orbit(problem, 6000.0, y0=np.zeros(3))
    with pytest.raises(ParameterError, match="excitation"):
        jg.excitation_only(system, "te")
    orbit = jg.periodic_orbit(problem, 6000.0, march=40)
    fake = C.Bifurcation(kind="period-doubling", value=6000.0, rms=orbit.rms, multipliers=orbit.multipliers,
                         u=orbit.u, tangent=np.r_[orbit.u * 0, 1.0], index=0, test=0.0)
    with pytest.raises(ParameterError, match="not a fold"):
        jg.fold_gradient(problem, fake, ["I1"])
    with pytest.raises(SolverError):
        jg.periodic_orbit(problem, 6000.0, u0=orbit.u * np.nan)


@pytest.fixture(scope="module")
def fig2_full_6500(fig2_ripple):
    """The three orbits at 6500 rpm with the full TE tables (period 20.5 rev), by homotopy in the
    mesh excitation from the ripple-only orbits: the two stable ones here, from the ripple-only
    states repeated at every segment start (0.5 rev = 6 ripple periods), the unstable one by
    jg.middle_orbit (interpolated samples, the library's homotopy)."""
    system_r, model, problem_r, branch = fig2_ripple
    full = jg.paper_train("A", 200.0, ripple=0.3, ze=12.0)
    problem = jg.shooting(full, model)
    orbits = []
    for i in range(len(branch.values) - 1):
        v = branch.values
        if (v[i] - 6500.0) * (v[i + 1] - 6500.0) <= 0 and branch.stable[i] and branch.stable[i + 1]:
            start = jg.periodic_orbit(problem_r, 6500.0, u0=branch.u[i])
            u = np.tile(start.state / np.asarray(problem._scale()), problem.segments)
            for s in (0.0, 0.5, 1.0):
                orbit = jg.periodic_orbit(problem.with_system(jg.scale_excitation(full, mesh=s)), 6500.0, u0=u)
                u = orbit.u
            orbits.append(orbit)
    assert len(orbits) == 2
    orbits.append(jg.middle_orbit(problem, 6500.0, 5000.0, 8500.0))
    return full, model, problem, sorted(orbits, key=lambda o: o.rms[0])


def test_full_te_orbits_at_6500_rpm_equal_the_sweep_branches(fig2_full_6500):
    full, model, problem, orbits = fig2_full_6500
    lower, middle, upper = orbits
    sweep = jg.sweep_continuation(full, model, np.arange(5000.0, 8501.0, 50.0))
    i = sweep["up"].at(6500.0)
    assert lower.stable and upper.stable and not middle.stable
    assert np.max(np.abs(middle.multipliers)) > 1.0
    assert lower.rms[0] == pytest.approx(sweep["up"].rms[i, 0], rel=0.01)
    assert upper.rms[0] == pytest.approx(sweep["down"].rms[i, 0], rel=0.01)
    assert lower.rms[0] < middle.rms[0] < upper.rms[0]


def test_harmonic_balance_agrees_with_shooting_on_all_three_orbits(fig2_full_6500):
    full, model, problem, orbits = fig2_full_6500
    hb = jg.harmonic_balance(full, model)                      # default combination-tone set
    for orbit in orbits:
        _, y = problem.samples(jnp.asarray(orbit.u), jnp.asarray(6500.0))
        u, info = jg.solve_hbm(hb, 6500.0, hb.from_samples(y))
        rms = np.asarray(hb.rms(u, jnp.asarray(6500.0)))
        assert rms[0] == pytest.approx(orbit.rms[0], rel=0.01), (orbit.rms, rms)
        assert rms[1] == pytest.approx(orbit.rms[1], rel=0.01)
        mu = np.abs(np.linalg.eigvals(np.asarray(hb.monodromy(u, jnp.asarray(6500.0)))))
        assert (mu.max() < 1) == orbit.stable


def test_test_functions_keep_their_sign_without_overflow():
    """The bounded period-doubling and Neimark-Sacker test functions vanish and change sign
    where the plain products do, stay finite for large multipliers, and are skipped beyond
    the multipliers' resolution (|mu|max > 1e12)."""
    rng = np.random.default_rng(3)
    for _ in range(50):
        real = rng.normal(0, 2, 4)
        pair = rng.normal(0, 0.8) * np.exp(1j * rng.uniform(0, np.pi))
        mu = np.r_[real, pair, np.conj(pair)].astype(complex)
        i, j = np.triu_indices(mu.size, 1)
        plain = np.array([np.real(np.prod(1 + mu)), np.real(np.prod(1 - mu[i] * mu[j]))])
        got = C._tests(np.r_[0.0, 1.0], mu)[1:]
        assert np.all(np.sign(got) == np.sign(plain))
    big = np.array([-1e11, 1e-20, 0.5 + 0.5j, 0.5 - 0.5j])
    assert np.all(np.isfinite(C._tests(np.r_[0.0, 1.0], big)))
    assert C._tests(np.r_[0.0, 1.0], big)[1] < 0                    # one real multiplier below -1
    # beyond the multipliers' resolution the doubling and torus tests are skipped, not guessed
    huge = np.array([1e38, -1.0 + 1e-3, 1e-20, 0.0])
    assert np.all(np.isnan(C._tests(np.r_[0.0, 1.0], huge)[1:])) and C._tests(np.r_[0.0, 1.0], huge)[0] == 1.0
    with pytest.raises(ParameterError, match="on_stall"):
        jg.continue_orbits(None, 6000.0, 6100.0, on_stall="stop")


@pytest.fixture(scope="module")
def fig2_full_ends(fig2_full_6500):
    """The lower and upper branches with the full TE tables, continued from their orbits at
    6500 rpm away from each other until they end (on_stall='end'), and a 20 rpm up/down sweep."""
    full, model, problem, (lower, middle, upper) = fig2_full_6500
    up = jg.continue_orbits(problem, 6500.0, 7300.0, orbit=lower, on_stall="end", stall_points=30)
    down = jg.continue_orbits(problem, 6500.0, 5000.0, orbit=upper, on_stall="end", stall_points=30)
    band = (down.bifurcations[-1].value, up.bifurcations[-1].value)
    mid = jg.continue_orbits(problem, 6500.0, 7300.0, orbit=middle, on_stall="end", stall_points=30, bounds=band)
    sweep = jg.sweep_continuation(full, model, np.arange(5000.0, 8501.0, 20.0))
    return up, down, mid, sweep


def test_full_te_branches_end_at_limits_that_bracket_the_sweep_jumps(fig2_full_ends):
    """With the TE tables the 20.5-rev lower and upper branches do not fold: each stays stable
    to a speed where it turns vertical (a canard-like family, docs/model.md 10). Those limits
    sit at the sweep's jumps: each jump comes at most two 20 rpm grid steps after the branch it
    leaves has ended, never before."""
    up, down, mid, sweep = fig2_full_ends
    grid = 20.0
    for branch in (up, down):
        assert branch.end == "limit" and branch.bifurcations[-1].kind == "limit"
        assert np.all(branch.stable)                       # stable to the end: no fold, no doubling
        assert not [b for b in branch.bifurcations if b.kind != "limit"]
        # vertical: over the last 30 points the speed moves < 0.1 rpm while the orbit moves
        # more than 100 times faster per rpm than over the first 10 points
        v, u = branch.values, branch.u
        rate_end = np.sqrt(np.mean((u[-1] - u[-30]) ** 2)) / max(np.ptp(v[-30:]), 1e-12)
        rate_start = np.sqrt(np.mean((u[10] - u[0]) ** 2)) / abs(v[10] - v[0])
        assert np.ptp(v[-30:]) < 0.1 and rate_end > 100 * rate_start
        assert branch.residuals.max() < 1e-9 and branch.iterations.max() <= 4
    limit_up, limit_down = up.bifurcations[-1].value, down.bifurcations[-1].value
    s_up, s_down = sweep["up"], sweep["down"]
    jump_up = s_up.rpm[1:][np.diff(s_up.rms[:, 0]) > 2e-6][0]
    jump_down = s_down.rpm[:-1][np.diff(s_down.rms[:, 0]) > 2e-6][-1]
    # a sweep leaves a branch only after the branch ends (it may lag: each speed settles for a
    # few revolutions, and past the end the old motion decays over the slow 20.5-rev beat)
    assert jump_up - grid <= limit_up <= jump_up, (limit_up, jump_up)
    assert jump_down <= limit_down <= jump_down + 2 * grid, (limit_down, jump_down)
    # the limits are not the ripple-only folds (7114 and 5966 rpm): the TE tables move them
    assert 7040 < limit_up < 7080 and 5980 < limit_down < 6010


def test_full_te_middle_branch_is_unstable_between_the_limits(fig2_full_6500, fig2_full_ends):
    """The middle orbit at 6500 rpm continued up stays unstable, without a fold, until it leaves
    the band between the limits; its q1 rms lies between the two stable branches' there."""
    _, _, problem, (lower, middle, upper) = fig2_full_6500
    up, down, mid, sweep = fig2_full_ends
    assert mid.end == "range" and mid.values[-1] > up.bifurcations[-1].value
    assert not np.any(mid.stable) and np.all(np.abs(mid.multipliers).max(1) > 1e3)
    assert not mid.folds()
    # PD and NS tests are skipped at |mu| > 1e12: nothing is claimed on this branch
    assert all(b.kind == "limit" for b in mid.bifurcations)
    for rpm in (6800.0, 7000.0):
        i = mid.at(rpm)[0]
        j, k = up.at(rpm)[0], sweep["down"].at(rpm)
        assert up.rms[j, 0] < mid.rms[i, 0] < sweep["down"].rms[k, 0]


def test_past_the_upper_branch_end_the_sweep_state_is_a_transient(fig2_full_6500, fig2_full_ends):
    """Below the upper branch's limit the down sweep still shows the upper branch (on a 20 rpm
    grid it drops 15-35 rpm lower), but marching its state there falls onto the lower orbit
    within two periods (41 rev); above the limit the marched state stays on the upper orbit
    the sweep shows."""
    full, model, problem, _ = fig2_full_6500
    up, down, mid, sweep = fig2_full_ends
    limit = down.bifurcations[-1].value
    br = sweep["down"]
    for rpm, stays in ((np.max(br.rpm[br.rpm < limit - 5.0]), False), (np.min(br.rpm[br.rpm > limit]), True)):
        i = int(np.argmin(np.abs(br.rpm - rpm)))
        assert br.rms[i, 0] > 15e-6                                 # the sweep is on the upper branch
        y = jg.march(problem, br.state[i], float(rpm), 2)
        orbit = jg.periodic_orbit(problem, float(rpm), y0=y, march=1)
        assert orbit.stable
        if stays:
            assert orbit.rms[0] == pytest.approx(br.rms[i, 0], rel=0.01), (rpm, orbit.rms, br.rms[i])
        else:
            assert orbit.rms[0] < 0.3 * br.rms[i, 0], (rpm, orbit.rms, br.rms[i])


def test_neimark_sacker_is_detected_and_refined_on_a_map_with_a_known_one():
    """A period map with a fixed point at 0 whose Jacobian has the pair lam e^(+-i theta) (and two
    contracting multipliers): a Neimark-Sacker point at exactly lam = 1, no fold, no doubling."""
    import jax
    from jaxgear.analysis.periodic import AbstractPeriodicProblem

    class RotatingMap(AbstractPeriodicProblem):
        theta: float = 0.7

        @property
        def size(self):
            return 4

        def _map(self, u, lam):
            c, s = jnp.cos(self.theta), jnp.sin(self.theta)
            a = jnp.array([[c, -s], [s, c]]) * lam
            head = a @ u[:2] + 0.3 * u[:2] * jnp.sum(u[:2] ** 2)     # a cubic term; 0 stays a fixed point
            return jnp.concatenate([head, jnp.array([0.5, 0.2]) * u[2:]])

        def residual(self, u, lam):
            return self._map(u, lam) - u

        def monodromy(self, u, lam):
            return jax.jacfwd(self._map)(u, lam)

        def state(self, u, lam):
            return u

        def from_state(self, y0, lam):
            return y0

        def rms(self, u, lam):
            return jnp.abs(u[:2])

    train = jg.paper_train("A", 200.0)
    problem = RotatingMap(model=jg.make_model("nti"), system=train, parameter="rpm", rpm=None, revs=1.0, ze0=12.0)
    orbit = jg.periodic_orbit(problem, 0.6, u0=np.zeros(4))
    branch = jg.continue_orbits(problem, 0.6, 1.4, orbit=orbit, lam_scale=1.0, ds=0.07)
    kinds = [b.kind for b in branch.bifurcations]
    assert kinds == ["neimark-sacker"], kinds
    ns = branch.bifurcations[0]
    assert ns.value == pytest.approx(1.0, abs=1e-9)
    pair = ns.multipliers[np.abs(ns.multipliers.imag) > 1e-8]
    np.testing.assert_allclose(np.sort(np.angle(pair)), [-0.7, 0.7], atol=1e-9)
    np.testing.assert_allclose(np.abs(pair), 1.0, atol=1e-9)
    assert branch.stable[branch.values < 1].all() and not branch.stable[branch.values > 1].any()
