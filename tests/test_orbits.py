"""Periodic orbits, Floquet stability, continuation, bifurcations and fold gradients
(jaxgear.analysis.shooting / continuation / folds), against independent methods: diffrax's
adaptive Tsit5 (jg.simulate, not the RK4 map the shooting residual is built from), up and
down sweeps of the same model, and central differences of the fold speed itself. The Fig. 2
case with the full TE tables (20.5-revolution orbits) is in tests/test_orbits_full_te.py."""

import json

import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear._errors import ParameterError, SolverError
from jaxgear.analysis import continuation as C
from jaxgear.analysis.design import get_param, set_param
from jaxgear.examples import example_train


def march_errors(problem, orbit, periods, y0=None):
    """The orbit against diffrax's adaptive Tsit5 (jg.simulate, rtol = atol = 1e-10), an
    integrator independent of the RK4 map the shooting residual is built from, marched
    ``periods`` fundamental periods from y0 at t = 0 (default the orbit's own state).

    Returns (rms error, end error): the largest relative difference of the rms over the last
    period (sampled at the shooting's step times) and of the coordinates at its end (phase 0),
    each coordinate against its own rms. What is left after settling is the RK4 error of the
    shooting's steps (fourth order: test_adaptive_march_differs_by_the_rk4_error)."""
    from jaxgear.model.equations import coordinates, excitation, prepare

    lam = jnp.asarray(float(orbit.value))
    system, w1, period = problem.at(lam)
    tau = float(period)
    y0 = orbit.state if y0 is None else y0
    h = jg.simulate(system, problem.model, float(orbit.value), periods * tau * (1 + 1e-9),
                    y0=np.asarray(y0, float), sample_rate_hz=problem.steps / tau, rtol=1e-10, atol=1e-10)
    z = np.asarray(h.q)[-problem.steps:]
    rms = np.sqrt(np.mean((z - z.mean(0)) ** 2, axis=0))
    train, form = prepare(problem.model, system)
    z0 = np.asarray(coordinates(form, jnp.asarray(orbit.state), excitation(problem.model, train, 0.0, w1)))
    return (float(np.max(np.abs(rms / orbit.rms - 1))),
            float(np.max(np.abs(z[-1] - z0) / orbit.rms)))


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
    # the branch between them (along the arc) is unstable, the rest stable: stability changes at
    # the folds and only there (the points next to a fold may sit at |mu| = 1 within round-off)
    i_a, i_b = sorted(f.index for f in folds)          # fold k lies between points index, index + 1
    k = np.arange(len(branch.values))
    between = (k > i_a + 1) & (k < i_b)
    outside = (k < i_a) | (k > i_b + 1)
    assert between.sum() >= 5 and outside.sum() >= 5
    assert not branch.stable[between].any(), np.where(between & branch.stable)
    assert branch.stable[outside].all(), np.where(outside & ~branch.stable)
    # ... and the speed turns there: up to the first fold, back down between them, up again after
    d = np.diff(branch.values)
    assert np.all(d[:i_a] > 0) and np.all(d[i_a + 1:i_b] < 0) and np.all(d[i_b + 1:] > 0)
    # a fold (saddle-node) loses stability through +1: on the middle branch exactly one
    # multiplier lies outside the unit circle, and it is real and positive
    mu = branch.multipliers[between]
    assert np.all(np.sum(np.abs(mu) > 1, axis=1) == 1)
    assert np.all(np.abs(mu[:, 0].imag) < 1e-9 * np.abs(mu[:, 0])) and np.all(mu[:, 0].real > 1)
    # at 6500 rpm: two stable orbits = the sweep's lower and upper branch, one unstable between
    at = _stable_at(branch, 6500.0)
    assert len(at["stable"]) == 2 and len(at["unstable"]) == 1
    lo_s, hi_s = sorted(at["stable"])
    i = up.at(6500.0)
    assert lo_s == pytest.approx(up.rms[i, 0], rel=0.01)
    assert hi_s == pytest.approx(down.rms[i, 0], rel=0.01)
    assert lo_s < at["unstable"][0] < hi_s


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
    # (over 1000 rpm about the cusp: the two folds there lie within tens of rpm of it)
    lo, hi = curve.cusp_at - 500.0, curve.cusp_at + 500.0
    for offset, count in ((-0.01, 0), (0.01, 2)):
        p = jg.shooting(set_param(system, "ripple", curve.cusp + offset), model)
        b = jg.continue_orbits(p, lo, hi, orbit=jg.periodic_orbit(p, lo, march=60))
        assert len(b.folds()) == count, (curve.cusp, curve.cusp_at, offset)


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
    resonance (9765 rpm, met coming down from 12000 rpm); the switched branch is the period-2
    motion that time marching (adaptive Tsit5, not the shooting's RK4 map) settles on."""
    system = set_param(example_train("single-stage"), "mesh.m1.upsilon.1", 10e-6)
    model = jg.make_model("ntv", "exact")
    problem = jg.shooting(system, model)
    branch = jg.continue_orbits(problem, 12000.0, 9000.0,
                                orbit=jg.periodic_orbit(problem, 12000.0, march=200))
    pd = [b for b in branch.bifurcations if b.kind == "period-doubling"]
    assert len(pd) == 1 and np.min(np.abs(pd[0].multipliers + 1.0)) < 1e-6
    # the orbit loses stability there, through -1: stable above, unstable below
    above, below = branch.values > pd[0].value + 1.0, branch.values < pd[0].value - 1.0
    assert branch.stable[above].all() and not branch.stable[below].any() and below.any()
    assert np.all(branch.multipliers[below, 0].real < -1)
    # the doubled branch, followed down to where it has a stable orbit away from the doubling
    doubled = jg.switch_branch(problem, pd[0], 9400.0, 12000.0)
    assert doubled.parameter == "rpm"
    k = np.where(doubled.stable & (np.abs(doubled.values - pd[0].value) > 100))[0]
    assert k.size
    k = k[0]
    rpm = float(doubled.values[k])
    near = branch.u[np.argmin(np.abs(branch.values - rpm))]
    base = jg.periodic_orbit(problem, rpm, u0=near)
    assert not base.stable                          # past the period doubling
    # march from the base orbit, perturbed, for 400 periods: it settles on period 2 ...
    tau = float(problem.at(jnp.asarray(rpm))[2])
    h = jg.simulate(system, model, rpm, 402 * tau * (1 + 1e-9), y0=base.state + 1e-7,
                    sample_rate_hz=problem.steps / tau, rtol=1e-10, atol=1e-10)
    z = np.concatenate([np.asarray(h.q), np.asarray(h.qd)], axis=1)
    z400, z401, z402 = (z[j * problem.steps] for j in (400, 401, 402))
    size = np.max(np.abs(z400))
    # period 2 to the march's own floor: the orbit impacts, and its state 400 periods on moves
    # by 6e-8 to 1.2e-6 of its size with the last bits of the start (measured, rtol 1e-10)
    assert np.max(np.abs(z402 - z400)) < 1e-5 * size                        # period 2 ...
    assert np.max(np.abs(z401 - z400)) > 1e-2 * size                        # ... not period 1
    # ... whose rms is the switched branch's to the RK4 error of the shooting's steps
    last = np.asarray(h.q)[-2 * problem.steps:]
    rms = np.sqrt(np.mean((last - last.mean(0)) ** 2, axis=0))
    assert rms[0] == pytest.approx(doubled.rms[k, 0], rel=1e-3)
    # and Newton on the doubled period from the marched state lands on the branch's orbit
    big = problem.doubled()
    again = jg.periodic_orbit(big, rpm, y0=np.asarray(h.final_state), march=0)
    assert again.rms[0] == pytest.approx(doubled.rms[k, 0], rel=1e-4)


def test_adaptive_march_differs_by_the_rk4_error(fig2_ripple):
    """The ripple-only orbits at 6500 rpm (the lower one, and the upper one with tooth
    separation) against adaptive Tsit5 started on them over 15-30 ripple periods: they differ by
    the RK4 error of the shooting's steps, a few 1e-4 of the rms at 16 steps per cycle and
    sixteen times less at 32 (fourth order), the tolerance the other tests use."""
    system, model, problem, branch = fig2_ripple
    fine = jg.shooting(system, model, steps_per_cycle=32)
    picks = branch.at(6500.0, stable=True)
    assert len(picks) == 2
    for i in picks:
        orbit = jg.periodic_orbit(problem, 6500.0, u0=branch.u[i])
        orbit_fine = jg.periodic_orbit(fine, 6500.0, u0=orbit.u)
        # 30 and 15 periods: the same sample count, one compiled march for both
        e16, e32 = march_errors(problem, orbit, 30), march_errors(fine, orbit_fine, 15)
        assert max(e16) < 2e-3, e16
        # fourth order: 16x (measured 16-21x; a 2 % misplaced contact crossing gives 8x)
        assert e16[0] > 12 * e32[0] and e16[1] > 12 * e32[1], (e16, e32)


def test_compliant_countershaft_orbit_equals_an_adaptive_march():
    """A graph train with a shaft coordinate, the compliant countershaft, under the ripple alone
    (a period of one ripple cycle; the planetary stage is the next test)."""
    system = jg.excitation_only(set_param(example_train("compliant-countershaft"), "ripple", 0.2), "ripple")
    model = jg.make_model("nti", "exact")
    problem = jg.shooting(system, model, rpm_min=6000.0)
    assert problem.n == 3 and problem.rpm_min is None          # not stiff: 16 steps per cycle
    orbit = jg.periodic_orbit(problem, 6000.0, march=3)
    # Newton converged: a fixed point of one period of the RK4 map it solves
    y1 = jg.march_periods(problem, orbit.state, 6000.0, 1)
    assert np.max(np.abs(y1 - orbit.state)) < 1e-9 * (1 + np.max(np.abs(orbit.state)))
    with pytest.warns(DeprecationWarning, match="march_periods"):      # the former name
        assert np.array_equal(jg.march(problem, orbit.state, 6000.0, 1), y1)
    assert orbit.stable
    # independent: adaptive Tsit5 over 30 ripple periods (25 ms, several decay times) from the orbit
    errors = march_errors(problem, orbit, 30)
    assert max(errors) < 2e-3, errors


def test_planetary_orbits_converge_with_the_command_defaults(monkeypatch, capsys):
    """`jaxgear orbits` on the shipped planetary example (a planetary stage: six planet meshes)
    with its defaults (16 steps per cycle): at 5000 rpm the planet modes (12.2 kHz) took 2.9 rad
    per RK4 step, beyond RK4's stability limit, and Newton diverged (exit 3, residual 1e6; 6e230
    over 1500-2500 rpm). The steps are raised by the sweeps' rule (2 pi f_max h <= 2.5 at the
    lowest speed); the branch converges, and its orbits at both ends equal adaptive Tsit5."""
    import types
    from importlib.resources import files

    from jaxgear.analysis import response as resp
    from jaxgear.cli import main

    path = files("jaxgear.examples") / "planetary.toml"
    seen, real = {}, resp.frequency_response

    def spy(problem, *args, **kwargs):
        seen["problem"], seen["response"] = problem, real(problem, *args, **kwargs)
        return seen["response"]

    monkeypatch.setattr(resp, "frequency_response", spy)
    code = main(["orbits", "--config", str(path), "--ripple", "0.05", "--rpm", "5000:6500",
                 "--excitation", "ripple", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    d = json.loads(out)
    assert d["branch"]["end"] == "range" and min(d["branch"]["rpm"]) == pytest.approx(5000.0)
    problem, branch = seen["problem"], seen["response"].branches[0]
    f_max = float(np.max(jg.modes(problem.system).frequencies_hz))
    for rpm_min in (5000.0, 1500.0):           # the rule, at this range's low end and a lower one
        steps = problem.steps if rpm_min == 5000.0 else jg.shooting(problem.system, problem.model,
                                                                       rpm_min=rpm_min).steps
        h = 60.0 * problem.revs / (rpm_min * steps)
        assert 2 * np.pi * f_max * h <= 2.5, (rpm_min, steps)
    assert np.all(branch.residuals < 1e-9) and problem.rpm_min == 5000.0
    for i in (0, -1):
        assert branch.stable[i]
        orbit = types.SimpleNamespace(value=branch.values[i], state=branch.states[i], rms=branch.rms[i])
        errors = march_errors(problem, orbit, 20)
        assert max(errors) < 2e-3, (branch.values[i], errors)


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


def test_the_problem_interface_imports_no_method():
    """The interface module (what every solver works on) loads without any method behind it."""
    import subprocess
    import sys

    code = ("import sys, jaxgear.analysis.periodic.problem, jaxgear.analysis.periodic; "
            "print([m for m in sys.modules if m.startswith('jaxgear.analysis.')])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    loaded = eval(out.stdout.strip().splitlines()[-1])
    assert "jaxgear.analysis.periodic.problem" in loaded
    for method in ("shooting", "harmonic", "torus", "continuation", "orbit"):
        assert f"jaxgear.analysis.periodic.{method}" not in loaded, loaded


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
