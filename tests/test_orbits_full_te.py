"""Periodic orbits of the Fig. 2 case with the paper's full TE tables (period 20.5 input
revolutions, jaxgear.analysis.shooting / continuation / response), against independent
methods: diffrax's adaptive Tsit5 (jg.simulate, not the RK4 map the shooting residual is
built from), up and down sweeps of the same model on a 20 rpm grid (one sweep for the
file), and harmonic balance. The ripple-only S-curve (tests/test_orbits.py) seeds the
orbits by a homotopy in the mesh excitation.
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg

#: Points within 0.1 rpm (1e-4 of the 1000 rpm scale) that end a branch at a limit.
STALL_POINTS = 10
#: Tangent turn allowed per continuation step: cos of the angle (the default 0.99 creeps into
#: the limits point by point; 0.9 lets a step jump onto another part of the winding family).
MIN_COS = 0.95


def adaptive_march(problem, y0, rpm, periods, rtol=1e-10):
    """(state after ``periods`` fundamental periods from y0 at t = 0, rms about the mean of the
    coordinates over the last period at the shooting's step times), by diffrax's adaptive Tsit5
    (jg.simulate, rtol = atol = 1e-10): an integrator independent of the RK4 map of the shooting.
    The two differ by the RK4 error at 16 steps per cycle, about 2e-4 of the rms (fourth order:
    tests/test_orbits.py shows it falling 16x at twice the steps)."""
    system, _, period = problem.at(jnp.asarray(float(rpm)))
    tau = float(period)
    h = jg.simulate(system, problem.model, float(rpm), periods * tau * (1 + 1e-9), y0=np.asarray(y0, float),
                    sample_rate_hz=problem.steps / tau, rtol=rtol, atol=rtol)
    z = np.asarray(h.q)[-problem.steps:]
    return np.asarray(h.final_state), np.sqrt(np.mean((z - z.mean(0)) ** 2, axis=0))


def assert_matches_the_march(problem, orbit, y_marched, rms_marched, rel=1e-3):
    """The orbit against an adaptive march (RK4 error of the shooting: about 2e-4 of the rms)."""
    n = problem.n
    np.testing.assert_allclose(rms_marched[:n], orbit.rms[:n], rtol=rel)
    scale = float(np.max(orbit.rms[:n]))
    assert np.max(np.abs(y_marched[:n] - orbit.state[:n])) < 2 * rel * scale, (y_marched[:n], orbit.state[:n])


@pytest.fixture(scope="module")
def ripple_branch():
    """The ripple-only Fig. 2 S-curve over 5800-7300 rpm, through both folds (5966, 7114 rpm)."""
    system = jg.excitation_only(jg.paper_train("A", 200.0, ripple=0.3, ze=12.0), "ripple")
    problem = jg.shooting(system, jg.make_model("nti", "exact"))
    first = jg.periodic_orbit(problem, 5800.0, march=60)
    return problem, jg.continue_orbits(problem, 5800.0, 7300.0, orbit=first)


@pytest.fixture(scope="module")
def fig2_full():
    """Train A, 200 N m, That 0.3, Ze 12, NTI, exact backlash, the TE tables on: its shooting
    problem and the up and down sweeps on a 20 rpm grid (the one sweep of this file)."""
    full = jg.paper_train("A", 200.0, ripple=0.3, ze=12.0)
    model = jg.make_model("nti", "exact")
    sweep = jg.sweep_continuation(full, model, np.arange(5000.0, 8501.0, 20.0))
    return full, model, jg.shooting(full, model), sweep


@pytest.fixture(scope="module")
def fig2_full_6500(ripple_branch, fig2_full):
    """The three orbits at 6500 rpm with the full TE tables, from the ripple-only orbits: the two
    stable ones by Newton on the full problem from the ripple-only states repeated at every
    segment start (0.5 rev = 6 ripple periods; 1 and 3 iterations: the weak mesh excitation
    moves them little, a homotopy in it lands on the same orbits), the unstable one by
    jg.middle_orbit (interpolated samples, the library's homotopy in the mesh excitation).
    Sorted by q1 rms: lower, middle, upper."""
    problem_r, branch = ripple_branch
    full, model, problem, _ = fig2_full
    orbits = []
    for i in branch.at(6500.0, stable=True):
        start = jg.periodic_orbit(problem_r, 6500.0, u0=branch.u[i])
        u = np.tile(start.state / np.asarray(problem._scale()), problem.segments)
        orbits.append(jg.periodic_orbit(problem, 6500.0, u0=u))
    assert len(orbits) == 2
    orbits.append(jg.middle_orbit(problem, 6500.0, 5800.0, 7300.0))
    return sorted(orbits, key=lambda o: o.rms[0])


def test_shooting_orbit_is_the_marched_steady_state_and_newton_is_quadratic(fig2_full, fig2_full_6500):
    """Full TE tables, 6500 rpm, lower branch: diffrax marched from the static equilibrium
    settles on the orbit, its rms is the sweep's, and Newton from a perturbed start converges
    quadratically."""
    full, model, problem, sweep = fig2_full
    lower = fig2_full_6500[0]
    assert (problem.revs, problem.segments) == (20.5, 41)
    # Newton converged: the orbit is a fixed point of one period of the RK4 map it solves
    y1 = jg.march_periods(problem, lower.state, 6500.0, 1)
    assert np.max(np.abs(y1[:2] - lower.state[:2])) < 1e-12
    # independent: two periods (41 rev) of adaptive Tsit5 from the static equilibrium
    y, rms = adaptive_march(problem, jg.static_equilibrium(model, full), 6500.0, 2)
    assert_matches_the_march(problem, lower, y, rms)
    i = sweep["up"].at(6500.0)
    assert lower.rms[0] == pytest.approx(sweep["up"].rms[i, 0], rel=0.01)
    assert lower.stable and np.max(np.abs(lower.multipliers)) < 1e-10   # very damped over 20.5 rev
    # Newton from a 2 % perturbation: quadratic convergence (r_{k+1} <= C r_k^2)
    again = jg.periodic_orbit(problem, 6500.0, u0=lower.u * 1.02)
    r = again.residuals
    assert again.iterations <= 4 and r[-1] < 1e-9
    for k in range(len(r) - 2):
        if r[k + 1] > 1e-11:
            assert r[k + 1] < 10.0 * r[k] ** 2 + 1e-11, r


def test_full_te_orbits_at_6500_rpm_equal_the_sweep_branches(fig2_full, fig2_full_6500):
    full, model, problem, sweep = fig2_full
    lower, middle, upper = fig2_full_6500
    i = sweep["up"].at(6500.0)
    assert lower.stable and upper.stable and not middle.stable
    assert np.max(np.abs(middle.multipliers)) > 1e12
    # every multiplier resolved, however unstable the orbit: their product is det M, the
    # product of the segments' determinants (Liouville), which the product matrix's own
    # eigenvalues miss by many orders once |mu|max passes 1e12
    from jaxgear.analysis.periodic.compiled import _linearise
    blocks = np.asarray(_linearise(problem, jnp.asarray(middle.u), jnp.asarray(6500.0))[3])
    logdet = float(np.sum(np.linalg.slogdet(blocks)[1]))
    assert float(np.sum(np.log(np.abs(middle.multipliers)))) == pytest.approx(logdet, rel=1e-8, abs=1e-6)
    assert lower.rms[0] == pytest.approx(sweep["up"].rms[i, 0], rel=0.01)
    assert upper.rms[0] == pytest.approx(sweep["down"].rms[i, 0], rel=0.01)
    assert lower.rms[0] < middle.rms[0] < upper.rms[0]
    # the impacting upper orbit against adaptive Tsit5 started on it: it stays there
    y, rms = adaptive_march(problem, upper.state, 6500.0, 2)
    assert_matches_the_march(problem, upper, y, rms)


def test_harmonic_balance_agrees_with_shooting_on_all_three_orbits(fig2_full, fig2_full_6500):
    full, model, problem, _ = fig2_full
    hb = jg.harmonic_balance(full, model)                      # default combination-tone set
    monodromy = eqx.filter_jit(lambda p, u, lam: p.monodromy(u, lam))      # one program for the three
    for orbit in fig2_full_6500:
        _, y = problem.samples(jnp.asarray(orbit.u), jnp.asarray(6500.0))
        u, info = jg.solve_hbm(hb, 6500.0, hb.from_samples(y))
        rms = np.asarray(hb.rms(u, jnp.asarray(6500.0)))
        assert rms[0] == pytest.approx(orbit.rms[0], rel=0.01), (orbit.rms, rms)
        assert rms[1] == pytest.approx(orbit.rms[1], rel=0.01)
        mu = np.abs(np.linalg.eigvals(np.asarray(monodromy(hb, u, jnp.asarray(6500.0)))))
        assert (mu.max() < 1) == orbit.stable


@pytest.fixture(scope="module")
def fig2_full_ends(fig2_full, fig2_full_6500):
    """The lower and upper branches with the full TE tables, continued from their orbits at
    6500 rpm away from each other until they end (on_stall='end'), and the middle one between."""
    _, _, problem, _ = fig2_full
    lower, middle, upper = fig2_full_6500
    kw = dict(on_stall="end", stall_points=STALL_POINTS, min_cos=MIN_COS)
    up = jg.continue_orbits(problem, 6500.0, 7300.0, orbit=lower, **kw)
    down = jg.continue_orbits(problem, 6500.0, 5000.0, orbit=upper, **kw)
    band = (down.bifurcations[-1].value, up.bifurcations[-1].value)
    mid = jg.continue_orbits(problem, 6500.0, 7300.0, orbit=middle, bounds=band, **kw)
    return up, down, mid


def test_full_te_branches_end_at_limits_that_bracket_the_sweep_jumps(fig2_full, fig2_full_ends):
    """With the TE tables the 20.5-rev lower and upper branches do not fold: each stays stable
    to a speed where it turns vertical (a canard-like family, docs/model.md 10). Those limits
    sit at the sweep's jumps: each jump comes at most two 20 rpm grid steps after the branch it
    leaves has ended, never before."""
    sweep = fig2_full[3]
    up, down, mid = fig2_full_ends
    grid = 20.0
    for branch in (up, down):
        assert branch.end == "limit" and branch.bifurcations[-1].kind == "limit"
        assert np.all(branch.stable)                       # stable to the end: no fold, no doubling
        assert not [b for b in branch.bifurcations if b.kind not in ("limit", "grazing")]
        # vertical: over the last STALL_POINTS points the speed moves < 0.1 rpm while the orbit
        # moves more than 100 times faster per rpm than over the first 10 points
        v, u, n = branch.values, branch.u, STALL_POINTS
        rate_end = np.sqrt(np.mean((u[-1] - u[-n]) ** 2)) / max(np.ptp(v[-n:]), 1e-12)
        rate_start = np.sqrt(np.mean((u[10] - u[0]) ** 2)) / abs(v[10] - v[0])
        assert np.ptp(v[-n:]) < 0.1 and rate_end > 100 * rate_start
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


def test_the_lower_branch_grazes_and_its_limit_gathers_grazings(fig2_full, fig2_full_ends):
    """The lower branch grazes mesh 1's drive flank (its lowest q1 - e1 reaches b1) once, at
    7014.7 rpm (measured), where the up sweep (plain RK4 on a 20 rpm grid, an independent
    integration) starts to separate: nothing at 7000 rpm, some at 7020. From there each
    mesh-1 cycle that separates grazes on its own: the orbit's separation episodes go from 0
    to more than 100 by the limit (measured 14 at 7025 rpm, 58 at 7053, 126 at 7062.64), an
    accumulation of grazings in a few rpm that looks vertical. The upper branch separates
    once per ripple cycle all along (246 episodes over the 20.5 rev) and grazes nothing: its
    limit is not made by grazing (docs/model.md 10)."""
    _, _, problem, sweep = fig2_full
    up, down, _ = fig2_full_ends
    graze = [b for b in up.bifurcations if b.kind == "grazing"]
    assert [(b.mesh, b.flank, b.extreme) for b in graze] == [("m1", "drive", "min")]
    assert 7000.0 < graze[0].value < 7020.0
    assert not [b for b in down.bifurcations if b.kind == "grazing"]
    s_up = sweep["up"]
    assert s_up.separated_fraction[s_up.at(7000.0), 0] == 0 and s_up.separated_fraction[s_up.at(7020.0), 0] > 0
    b1 = float(jg.as_train(fig2_full[0]).half_backlash[0])

    def episodes(branch, i):
        d = np.asarray(problem.relative_deflections(branch.u[i], branch.values[i]))[:, 0]
        sep = d < b1
        return int(np.sum(sep & ~np.roll(sep, 1)))

    assert episodes(up, 0) == 0 and episodes(up, -1) > 100
    assert episodes(down, 0) == episodes(down, -1) == 246


def test_full_te_middle_branch_is_unstable_between_the_limits(fig2_full, fig2_full_ends):
    """The middle orbit at 6500 rpm continued up stays unstable, without a fold, until it leaves
    the band between the limits; its q1 rms lies between the two stable branches' there."""
    sweep = fig2_full[3]
    up, down, mid = fig2_full_ends
    assert mid.end == "range" and mid.values[-1] > up.bifurcations[-1].value
    assert not np.any(mid.stable) and np.all(np.abs(mid.multipliers).max(1) > 1e3)
    assert not mid.folds()
    # its multipliers (|mu| up to 1e38) come from the segment factors, so the period-doubling
    # and Neimark-Sacker tests run along it: no multiplier crosses -1 or the unit circle, and
    # no grazing either
    assert all(b.kind == "limit" for b in mid.bifurcations)
    for rpm in (6800.0, 7000.0):
        i = mid.at(rpm)[0]
        j, k = up.at(rpm)[0], sweep["down"].at(rpm)
        assert up.rms[j, 0] < mid.rms[i, 0] < sweep["down"].rms[k, 0]


def test_past_the_upper_branch_end_the_sweep_state_is_a_transient(fig2_full, fig2_full_ends):
    """Below the upper branch's limit the down sweep still shows the upper branch (on a 20 rpm
    grid it drops 15-35 rpm lower), but marching its state there falls onto the lower orbit
    within two periods (41 rev); above the limit the marched state stays on the upper orbit
    the sweep shows."""
    _, _, problem, sweep = fig2_full
    up, down, mid = fig2_full_ends
    limit = down.bifurcations[-1].value
    br = sweep["down"]
    for rpm, stays in ((np.max(br.rpm[br.rpm < limit - 5.0]), False), (np.min(br.rpm[br.rpm > limit]), True)):
        i = int(np.argmin(np.abs(br.rpm - rpm)))
        assert br.rms[i, 0] > 15e-6                                 # the sweep is on the upper branch
        y = jg.march_periods(problem, br.state[i], float(rpm), 2)
        orbit = jg.periodic_orbit(problem, float(rpm), y0=y, march=1)
        assert orbit.stable
        if stays:
            assert orbit.rms[0] == pytest.approx(br.rms[i, 0], rel=0.01), (rpm, orbit.rms, br.rms[i])
        else:
            assert orbit.rms[0] < 0.3 * br.rms[i, 0], (rpm, orbit.rms, br.rms[i])
