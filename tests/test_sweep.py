"""Steady-state sweeps: the paper's Fig. 2, the linear limit, model agreement, and the
fixed-step integrator against diffrax's adaptive one."""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear import figures


@pytest.fixture(scope="module")
def fig2_nti():
    """The Fig. 2 sweep (A, 200 Nm, That = 0.3, Ze = 12, 4-20 krpm step 100), both ways."""
    return figures.run_case("nti")


def test_fig2_jumps_and_coexistence(fig2_nti):
    """Sec. 2.2: softening jump at fe = fn1 with two stable motions in ~[6.15, 7.2] krpm."""
    s, _, res = fig2_nti
    up, down = res["up"], res["down"]
    fn1 = float(jg.modes(s).frequencies_hz[0])
    r_fn1 = 60 * fn1 / 12
    ranges = jg.coexistence(res, 0)
    main = max(ranges, key=lambda r: r[1] - r[0])
    # the wide range sits below fe = fn1 (softening), starting near the paper's 6.15 krpm
    assert 5800 <= main[0] <= 6500 and 7000 <= main[1] <= r_fn1 + 200, ranges
    # the up sweep jumps up at the end of the range, the down sweep jumps down at its start
    i_up = up.at(main[1])
    assert up.rms[i_up + 1, 0] > 1.5 * up.rms[i_up, 0]
    i_dn = down.at(main[0])
    assert down.rms[i_dn, 0] > 1.5 * down.rms[i_dn - 1, 0]
    # inside the range: down (upper branch) separates on mesh 1 only; up (lower) does not
    inside = (up.rpm > main[0] + 100) & (up.rpm < main[1] - 100)
    assert np.all(down.motion[inside, 0] >= 1) and np.all(down.motion[inside, 1] == 0)
    assert np.all(up.motion[inside] == 0)
    # the upper branch at the paper's point A (6150 rpm) separates on mesh 1 only
    assert list(down.motion[down.at(6150.0)]) == [1, 0]


def test_fig2_smaller_jump_near_fn2(fig2_nti):
    """A smaller jump with an asymmetric peak at fe = fn2: mesh 1 starts to separate there,
    the rms jumps by less than at fn1, and the up/down hysteresis is narrow."""
    s, _, res = fig2_nti
    fn2 = float(jg.modes(s).frequencies_hz[1])
    r_fn2 = 60 * fn2 / 12
    up = res["up"]
    near = np.abs(up.rpm - r_fn2) <= 400
    assert np.any(up.motion[near, 0] == 1) and np.all(up.motion[near, 1] == 0)
    ratio = up.rms[1:, 0] / up.rms[:-1, 0]
    main = max(jg.coexistence(res, 0), key=lambda r: r[1] - r[0])
    jump_fn1 = ratio[up.at(main[1])]
    jump_fn2 = np.max(ratio[near[:-1]])
    assert 1.2 < jump_fn2 < jump_fn1
    assert all(r[1] - r[0] <= 200 for r in jg.coexistence(res, 0, rtol=0.01)
               if abs(0.5 * (r[0] + r[1]) - r_fn2) < 500)
    # asymmetric: the rms climbs steeply on the low-speed side and falls off slowly
    i = int(np.argmax(np.where(near, up.rms[:, 0], 0)))
    assert up.rms[i, 0] - up.rms[i - 2, 0] > up.rms[i, 0] - up.rms[i + 2, 0]


def test_linear_ripple_equals_frequency_domain(train_a200):
    """Ripple 0.1: no separation, and the sweep equals the harmonic superposition within 1%."""
    s = eqx.tree_at(lambda s: s.motor.ripple, train_a200, jnp.array([0.1]))
    rpm = np.arange(4000.0, 20001.0, 1000.0)
    for name, dof in (("nti", 2), ("3dof", 3)):
        model = jg.make_model(name, stiffness="mean")
        res = jg.sweep_continuation(s, model, rpm, direction="up")
        up = res["up"]
        assert np.all(up.motion == 0)
        lin = np.array([np.asarray(jg.linear_response(s, r, dof).rms())[:2] for r in rpm])
        np.testing.assert_allclose(up.rms[:, :2], lin, rtol=0.01)


def test_nti_and_ntv_sweeps_agree(fig2_nti):
    """Sec. 2.2: NTI and NTV agree (Fig. 2), outside the jump points themselves."""
    _, _, nti = fig2_nti
    _, _, ntv = figures.run_case("ntv")
    for lab in ("up", "down"):
        a, b = nti[lab].rms[:, :2], ntv[lab].rms[:, :2]
        rel = np.abs(a / b - 1)
        assert np.median(rel) < 0.01
        assert np.mean(rel < 0.05) > 0.95
    ra = max(jg.coexistence(nti, 0), key=lambda r: r[1] - r[0])
    rb = max(jg.coexistence(ntv, 0), key=lambda r: r[1] - r[0])
    assert abs(ra[0] - rb[0]) <= 200 and abs(ra[1] - rb[1]) <= 200


@pytest.mark.parametrize("rpm", [6500.0, 12000.0])
def test_fixed_step_matches_adaptive_diffrax(fig2_nti, rpm):
    """Continue a swept steady state with diffrax Tsit5 (rtol 1e-9): same rms within 0.5%."""
    s, m, res = fig2_nti
    br = res["down"]
    i = br.at(rpm)
    _, t, q, _ = jg.record_steady(s, m, br, [rpm], windows=res.windows)
    w1 = 2 * np.pi * rpm / 60
    h = jg.simulate(s, m, rpm, float(t[0, -1]), y0=jnp.asarray(br.state[i]), t0=float(br.theta[i] / w1),
                    rtol=1e-9, atol=1e-9)
    rms_fixed = q[0, :, :2].std(0)
    rms_adapt = np.asarray(h.q[1:, :2]).std(0)
    np.testing.assert_allclose(rms_fixed, rms_adapt, rtol=5e-3)


def test_parallel_sweep_maps_both_branches(fig2_nti):
    """vmapped over speeds from two initial states: the lower branch from equilibrium and
    the upper one from the down sweep's states; both are steady (they reproduce the
    continuation's rms) and differ inside the coexistence range."""
    s, m, res = fig2_nti
    down = res["down"]
    sel = [down.at(r) for r in (6400.0, 6600.0, 6800.0)]
    rpm = down.rpm[sel]
    out = jg.sweep_parallel(s, m, rpm, {"lower": jg.static_equilibrium(m, s),
                                        "upper": jnp.asarray(down.state[sel])},
                            windows=res.windows, theta0=jnp.asarray(down.theta[sel]))
    np.testing.assert_allclose(out["upper"].rms[:, 0], down.rms[sel, 0], rtol=0.02)
    assert np.all(out["upper"].motion[:, 0] == 1) and np.all(out["lower"].motion[:, 0] == 0)
    assert np.all(out["upper"].rms[:, 0] > 2 * out["lower"].rms[:, 0])


def test_windows_follow_the_physics(train_a200):
    w = jg.choose_windows(train_a200, [4000.0, 20000.0])
    # slowest gear-mode decay time 1/(zeta w) of the 200 Nm system
    m = jg.modes(train_a200)
    tau = 1 / np.min(np.asarray(m.damping_ratios) * 2 * np.pi * np.asarray(m.frequencies_hz))
    assert w.settle_revs * 60 / 20000 >= 3 * tau
    assert w.measure_revs == 8.0                 # tau_f = 20.5 rev at Ze = 12 is capped
    s = eqx.tree_at(lambda s: s.motor.ze, train_a200, 10.0)   # GCD(20, 330/41, 10) = 10/41
    w = jg.choose_windows(s, [4000.0, 20000.0])
    assert w.measure_revs == pytest.approx(4.1, abs=1 / 16)
    assert "tau_f = 4.1 rev" in w.note


def test_smooth_sweep_is_close_to_exact(train_a200):
    s = eqx.tree_at(lambda s: s.motor.ripple, train_a200, jnp.array([0.3]))
    rpm = np.arange(6000.0, 7001.0, 250.0)
    a = jg.sweep_continuation(s, jg.make_model("nti"), rpm, direction="down")["down"]
    b = jg.sweep_continuation(s, jg.make_model("nti", "smooth", width=0.1e-6), rpm,
                              direction="down")["down"]
    np.testing.assert_allclose(b.rms[:, :2], a.rms[:, :2], rtol=0.01)
    assert np.array_equal(a.motion, b.motion)


def test_bad_direction(train_a200):
    with pytest.raises(jg.ParameterError, match="direction = 'sideways'"):
        jg.sweep_continuation(train_a200, jg.make_model("nti"), [5000.0], direction="sideways")


def test_reproduce_fig2_and_fig3(fig2_nti, tmp_path):
    """`reproduce fig2/fig3` draw from the cached sweeps; fig3's point A is on the upper branch."""
    figs, summary = figures.run_figure("fig2")
    assert set(figs) == {"fig2"}
    lo, hi = summary["nti"]["coexistence_q1_rpm"][0]
    assert 5800 <= lo <= 6500 and 7000 <= hi <= 7500
    assert summary["nti"]["impacting_rpm"]["down"]["mesh2"] == []
    figs, summary = figures.run_figure("fig3")
    assert summary["nti"]["motion"] == ["SSI", "NI"] and summary["ntv"]["motion"] == ["SSI", "NI"]
    from jaxgear.output import figure_bytes, write_all

    paths = write_all(tmp_path, {f"{k}.png": figure_bytes(f) for k, f in figs.items()})
    assert all(open(p, "rb").read(4) == b"\x89PNG" for p in paths)


# ---- result conventions and honest timing ---------------------------------------------
@pytest.fixture(scope="module")
def three_speeds(train_a200):
    """A 3-speed sweep, both ways, in chunks of 2 (shapes no other test compiles)."""
    s, m = train_a200, jg.make_model("nti", "exact")
    rpm = np.array([6400.0, 6600.0, 6800.0])
    return s, m, rpm, jg.sweep_continuation(s, m, rpm, direction="both", chunk=2)


def test_branches_are_numpy_ascending_and_aligned(three_speeds):
    """Both branches hold float64 numpy rows with the speeds ascending; row i of the down
    branch is the speed reached from row i + 1 (run order top down): restarting the same
    integrator from row i + 1's state and shaft angle, settling as the continuation does,
    reproduces row i (and row i - 1 for the up branch)."""
    import dataclasses

    s, m, rpm, res = three_speeds
    for br in res.branches.values():
        np.testing.assert_array_equal(br.rpm, rpm)
        for f in ("rms", "p2p", "mean", "state", "theta", "force_rms", "torque_rms"):
            a = getattr(br, f)
            assert isinstance(a, np.ndarray) and a.dtype == np.float64, f
            assert a.shape[0] == rpm.size, f
    w = dataclasses.replace(res.windows, start_revs=res.windows.settle_revs)
    for lab, src in (("down", slice(1, None)), ("up", slice(0, -1))):
        br = res[lab]
        dst = slice(0, -1) if lab == "down" else slice(1, None)
        again = jg.sweep_parallel(s, m, rpm[dst], {"from": jnp.asarray(br.state[src])}, windows=w,
                                  theta0=jnp.asarray(br.theta[src]))["from"]
        np.testing.assert_allclose(again.rms, br.rms[dst], rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(again.state, br.state[dst], rtol=1e-9, atol=1e-12)


def test_motion_names_shaped_like_motion(three_speeds):
    from jaxgear.analysis.metrics import MOTION_NAMES

    for br in three_speeds[3].branches.values():
        names = br.motion_names()
        assert np.array(names).shape == br.motion.shape        # (speeds, meshes)
        assert all(names[i][j] == MOTION_NAMES[int(br.motion[i, j])]
                   for i in range(br.motion.shape[0]) for j in range(br.motion.shape[1]))


def test_parallel_sweep_returns_speeds_ascending(three_speeds):
    s, m, rpm, res = three_speeds
    w = res.windows
    fwd = jg.sweep_parallel(s, m, rpm, windows=w)["equilibrium"]
    rev = jg.sweep_parallel(s, m, rpm[::-1], windows=w)["equilibrium"]
    np.testing.assert_array_equal(rev.rpm, rpm)
    np.testing.assert_allclose(rev.rms, fwd.rms, rtol=1e-12)
    np.testing.assert_allclose(rev.state, fwd.state, rtol=1e-12, atol=1e-18)


def test_parallel_sweep_split_over_threads_gives_the_same_numbers(three_speeds):
    """Speeds split over threads (each a vmapped call, the last chunk padded) give what one
    call gives; a bad worker count is refused by name."""
    s, m, _, res = three_speeds
    rpm = np.linspace(6000.0, 7000.0, 7)
    one = jg.sweep_parallel(s, m, rpm, windows=res.windows, workers=1)["equilibrium"]
    three = jg.sweep_parallel(s, m, rpm, windows=res.windows, workers=3)["equilibrium"]
    np.testing.assert_array_equal(three.rpm, rpm)
    np.testing.assert_allclose(three.rms, one.rms, rtol=1e-12)
    np.testing.assert_allclose(three.state, one.state, rtol=1e-12, atol=1e-18)
    np.testing.assert_array_equal(three.motion, one.motion)
    for bad in (0, 1.5, True):
        with pytest.raises(jg.ParameterError, match="workers"):
            jg.sweep_parallel(s, m, rpm, windows=res.windows, workers=bad)


def test_compile_time_is_reported_for_short_sweeps(three_speeds):
    """A sweep shorter than one chunk used to report compile 0.00 s; the first run of new
    shapes in this process does trace and compile (or load from the persistent cache), a
    repeat compiles nothing: no trace, lowering or compile event (counted, not timed: a
    ratio of two compile times races the machine's load and the cache's state)."""
    import jax

    from jaxgear import _runtime

    s, m, rpm, first = three_speeds
    assert 0.0 < first.timing_s["compile"] <= first.timing_s["total"]
    events = []

    def listener(event, duration, **kwargs):
        if event in _runtime.COMPILE_EVENTS:
            events.append(event)

    jax.monitoring.register_event_duration_secs_listener(listener)
    try:
        again = jg.sweep_continuation(s, m, rpm, direction="both", chunk=2, windows=first.windows)
    finally:
        jax.monitoring.unregister_event_duration_listener(listener)
    assert events == [] and again.timing_s["compile"] == 0.0


def test_cli_sweep_json_keeps_meshes_by_speeds(capsys):
    """The JSON payload keeps its documented layout: per branch, lists by mesh then speed."""
    import json

    from jaxgear.cli import main

    assert main(["sweep", "--train", "A", "--torque", "200", "--rpm", "6400,6600,6800", "--direction",
                 "up", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    up = d["up"]
    assert np.array(up["motion"]).shape == (2, 3) and np.array(up["rms_um"]).shape == (2, 3)
    assert d["timing_s"]["compile"] >= 0.0


def test_stiff_planet_modes_raise_the_steps_and_match_adaptive_diffrax():
    """The planetary example's planet modes (12.2 kHz) would take 4-8 rad per RK4 step at
    1-2 krpm with 16 steps per mesh cycle (RK4 diverges above 2.83): choose_windows raises
    the steps so that w_max h <= 2.5 at the lowest speed, and the sweep then agrees with
    diffrax's adaptive Tsit5 (rtol 1e-9) on every mesh."""
    from jaxgear.analysis.sweep import MAX_STEP_ANGLE
    from jaxgear.examples import example_train

    s = example_train("planetary")
    m = jg.make_model("ntv")
    rpm = np.array([1500.0, 1600.0])
    w = jg.choose_windows(s, rpm)
    f_max = float(np.max(np.asarray(jg.modes(s).frequencies_hz)))
    h = 60.0 / (rpm.min() * w.steps_per_rev)
    assert 0.9 * MAX_STEP_ANGLE < 2 * np.pi * f_max * h <= MAX_STEP_ANGLE
    assert "raised from 288" in w.note
    br = jg.sweep_continuation(s, m, rpm, direction="up", windows=w)["up"]
    nm = len(s.meshes)
    for r in rpm:
        i = br.at(r)
        _, t, q, _ = jg.record_steady(s, m, br, [r], windows=w)
        w1 = 2 * np.pi * r / 60
        ad = jg.simulate(s, m, r, float(t[0, -1]), y0=jnp.asarray(br.state[i]), t0=float(br.theta[i] / w1),
                         rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(q[0, :, :nm].std(0), np.asarray(ad.q[1:, :nm]).std(0), rtol=1e-3)


def test_step_rule_leaves_stable_steps_alone(train_a200):
    """The paper's train (highest mode 1.93 kHz) keeps 16 steps per mesh-1 cycle down to
    1000 rpm (2.27 rad per step); at 500 rpm the rule raises them."""
    assert jg.choose_windows(train_a200, [1000.0, 20000.0]).steps_per_rev == 320
    w = jg.choose_windows(train_a200, [500.0, 20000.0])
    assert w.steps_per_rev > 320 and "raised from 320" in w.note


def test_a_sweep_converts_the_paper_system_to_its_graph_once(train_a200, monkeypatch):
    """Data flows one way (issue 26): the paper's Drivetrain becomes its GearTrain at the
    entrance of a sweep, and the windows, the excitation table, the start state and both
    lanes take that train (each used to convert it again: ten conversions per sweep)."""
    from jaxgear.model import graph

    calls = []
    real = graph.paper_graph
    monkeypatch.setattr(graph, "paper_graph", lambda s: calls.append(s) or real(s))
    model = jg.make_model("nti")
    res = jg.sweep_continuation(train_a200, model, [6000.0, 6100.0], direction="both")
    assert len(calls) == 1
    par = jg.sweep_parallel(train_a200, model, [6000.0, 6100.0], windows=res.windows)
    assert len(calls) == 2
    assert np.all(np.isfinite(res["up"].rms)) and np.all(np.isfinite(par["equilibrium"].rms))
