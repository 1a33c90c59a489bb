"""Design optimisation pieces (jaxgear.analysis.optimise): the bounded optimiser on closed-form
objectives, the mesh-order penalty against its closed form, resonance speeds against the
linear forced response, and the band margin on the (cheap) linear response."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optax
import pytest

import jaxgear as jg


def _quadratic(centre, scale):
    c, s = {n: float(v) for n, v in centre.items()}, {n: float(v) for n, v in scale.items()}
    return lambda p: sum(((p[n] - c[n]) / s[n]) ** 2 for n in c)


# ---- the bounded optimiser --------------------------------------------------------
def test_minimum_outside_the_bounds_lands_on_the_bound():
    """J = ((I1 - 0.05)/0.01)^2 + ((I23 - 0.1)/0.02)^2 with I1 in [0.006, 0.024] kg m^2: the
    unconstrained minimum I1 = 0.05 lies above the box, so the optimum is I1 = 0.024 exactly
    (the projection), I23 = 0.1 inside."""
    f = _quadratic({"I1": 0.05, "I23": 0.1}, {"I1": 0.01, "I23": 0.02})
    h = jg.minimise(f, {"I1": 0.012, "I23": 0.06}, {"I1": (0.006, 0.024), "I23": (0.05, 0.2)},
                     optimiser=optax.sgd(0.005), steps=150, tol=0.0)
    best = h.best_params
    assert best["I1"] == 0.024
    assert best["I23"] == pytest.approx(0.1, abs=1e-6)
    assert h.best_value == pytest.approx(f({"I1": 0.024, "I23": 0.1}), rel=1e-9)
    assert len(h) <= 151 and h.path().shape == (len(h), 2)
    assert h.values[0] == pytest.approx(f({"I1": 0.012, "I23": 0.06}))
    assert isinstance(h.values, np.ndarray) and h.values.dtype == np.float64
    assert np.all(h.params["I1"] <= 0.024) and np.all(h.params["I1"] >= 0.006)
    # the recorded gradient is dJ/dp at the iterate (closed form)
    assert h.gradients["I23"][0] == pytest.approx(2 * (0.06 - 0.1) / 0.02 ** 2)


def test_minimum_inside_the_bounds_is_found_by_adam():
    """Adam (the default) on a quadratic whose minimum (ze = 17.3, That = 0.12) lies inside the
    box converges to it: within 1% of each range."""
    f = _quadratic({"ze": 17.3, "ripple": 0.12}, {"ze": 5.0, "ripple": 0.1})
    sched = optax.exponential_decay(0.05, transition_steps=40, decay_rate=0.3)
    h = jg.minimise(f, {"ze": 30.0, "ripple": 0.3}, {"ze": (8.0, 40.0), "ripple": (0.0, 0.5)},
                     optimiser=optax.adam(sched), steps=150)
    assert h.best_params["ze"] == pytest.approx(17.3, abs=0.32)
    assert h.best_params["ripple"] == pytest.approx(0.12, abs=0.005)
    assert h.values[h.best] < 1e-3 * h.values[0]


def test_budget_is_a_projection_onto_box_and_half_space():
    """J = |p - (1, 1)|^2 on [0, 1]^2 with p1 + p2 <= 1: the optimum is the projection of (1, 1)
    onto the budget line, (0.5, 0.5); every iterate respects the budget."""
    f = _quadratic({"I1": 1.0, "I23": 1.0}, {"I1": 1.0, "I23": 1.0})
    budget = jg.Budget({"I1": 1.0, "I23": 1.0}, 1.0)
    h = jg.minimise(f, {"I1": 0.9, "I23": 0.1}, {"I1": (0.0, 1.0), "I23": (0.0, 1.0)},
                     optimiser=optax.sgd(0.1), steps=100, budget=budget)
    assert h.best_params["I1"] == pytest.approx(0.5, abs=1e-6)
    assert h.best_params["I23"] == pytest.approx(0.5, abs=1e-6)
    assert np.all(h.params["I1"] + h.params["I23"] <= 1.0 + 1e-12)


def test_penalty_is_added_with_its_gradient():
    """objective + penalty: the minimum of (x - 1)^2 + 3 x^2 is x = 1/4."""
    h = jg.minimise(lambda p: (p["ze"] - 1.0) ** 2, {"ze": 0.9}, {"ze": (-2.0, 2.0)},
                     optimiser=optax.sgd(0.005), steps=200, penalty=lambda p: 3.0 * p["ze"] ** 2)
    assert h.best_params["ze"] == pytest.approx(0.25, abs=1e-6)
    assert h.objective[h.best] == pytest.approx(0.75 ** 2, rel=1e-5)


@pytest.mark.parametrize("kwargs, match", [
    (dict(bounds={"I1": (0.02, 0.01)}), r"bounds of I1 = \(0.02, 0.01\) kg m\^2: need finite lo < hi"),
    (dict(bounds={}), "no \\(lo, hi\\) for parameter 'I1'"),
    (dict(params0={"I1": 0.5}), r"I1 = 0.5 kg m\^2: the start lies outside its bounds"),
    (dict(steps=-1), "steps = -1"),
    (dict(budget=None, params0={}), "params0 is empty"),
])
def test_minimise_bad_input(kwargs, match):
    args = dict(params0={"I1": 0.012}, bounds={"I1": (0.006, 0.024)}, steps=1)
    args.update(kwargs)
    with pytest.raises(jg.ParameterError, match=match):
        jg.minimise(lambda p: p["I1"] ** 2, args.pop("params0"), args.pop("bounds"), **args)


def test_budget_that_cannot_be_met_is_refused():
    with pytest.raises(jg.ParameterError, match="budget: limit = 0.001 cannot be met"):
        jg.minimise(lambda p: p["I1"], {"I1": 0.012}, {"I1": (0.006, 0.024)},
                     budget=jg.Budget({"I1": 1.0}, 0.001))


# ---- the mesh-order penalty -------------------------------------------------------
def test_mesh_orders_of_the_paper_train(train_a200):
    """Z1 = 20 and Z1 Z3 / Z2 = 20 * 33 / 82 = 8.0488 (Table 1), with their harmonics."""
    m = jg.mesh_orders(train_a200, harmonics=2)
    np.testing.assert_allclose(m, sorted([20.0, 40.0, 330.0 / 41.0, 660.0 / 41.0]), rtol=1e-12)
    z2 = 330.0 / 41.0                                   # default: the 3 harmonics of Tables 2, 4
    np.testing.assert_allclose(jg.mesh_orders(train_a200), sorted([20.0, 40.0, 60.0, z2, 2 * z2, 3 * z2]))


def test_mesh_order_penalty_closed_form(train_a200):
    """P = sum_m (1 - u^2)^3, u = (Ze - m) / w, |u| < 1: exactly 0 at least w from every mesh
    order (Ze = 12, 28: the nearest orders 8.05, 16.1, 24.1, 32.2 are > 3.8 away), 1 on an
    isolated order (Ze = 20), (3/4)^3 at half a width, and its derivative -6 u (1 - u^2)^2 / w.
    Five mesh harmonics: 40 = 2 Z1 and 40.24 = 5 Z1 Z3 / Z2 overlap."""
    w = 0.5
    pen = lambda z: float(jg.mesh_order_penalty(z, train_a200, width=w, harmonics=5))  # noqa: E731
    for z in (12.0, 28.0, 20.0 + w, 20.0 - w, 36.0):
        assert pen(z) == 0.0
    assert pen(20.0) == pytest.approx(1.0, abs=1e-15)
    assert pen(20.0 + w / 2) == pytest.approx(0.75 ** 3, rel=1e-12)
    assert pen(330.0 / 41.0 - 0.1) == pytest.approx((1 - 0.2 ** 2) ** 3, rel=1e-12)
    assert pen(40.12) == pytest.approx(2 * (1 - (0.12 / w) ** 2) ** 3, rel=0.02)    # both bumps
    u = 0.3
    g = float(jax.grad(lambda z: jg.mesh_order_penalty(z, train_a200, width=w))(20.0 + u * w))
    assert g == pytest.approx(-6 * u * (1 - u ** 2) ** 2 / w, rel=1e-12)
    assert float(jax.grad(lambda z: jg.mesh_order_penalty(z, train_a200, width=w))(12.0)) == 0.0
    z2 = 330.0 / 41.0                           # 6 Z2 = 48.29: not in the tables' 3 harmonics
    assert float(jg.mesh_order_penalty(6 * z2, train_a200)) == 0.0
    assert float(jg.mesh_order_penalty(6 * z2, train_a200, harmonics=6)) == pytest.approx(1.0)
    with pytest.raises(jg.ParameterError, match="width = 0 orders"):
        jg.mesh_order_penalty(20.0, train_a200, width=0)


# ---- resonance speeds and the band margin -----------------------------------------
def _ripple_only(system):
    """``system`` with no mesh excitation (transmission error harmonics zero): only the ripple
    at Ze w1 drives the linear response, whose peaks sit at 60 f_n / Ze."""
    meshes = system.meshes
    return eqx.tree_at(lambda t: [m.delta for m in t.meshes] + [m.upsilon for m in t.meshes], system,
                       [jnp.zeros_like(m.delta) for m in meshes]
                       + [jnp.zeros_like(m.upsilon) for m in meshes])


def test_resonance_speeds_are_the_linear_response_peaks(train_a200):
    """60 f_n / Ze from the modes is where the ripple-driven linear response peaks (within the
    damped shift, 1%), for both gear modes."""
    s = _ripple_only(jg.set_params(train_a200, {"ripple": 0.3, "ze": 12.0}))
    res = jg.resonance_speeds(s, [12.0])
    fn = np.asarray(jg.modes(s).frequencies_hz)
    np.testing.assert_allclose(res[0], 60 * fn / 12.0, rtol=1e-12)
    for i, r in enumerate(res[0]):
        grid = np.linspace(0.95 * r, 1.05 * r, 201)
        q = jg.linear_sweep(s, grid)[:, i]          # mode 1 shows in q1, mode 2 in q2 most
        assert grid[np.argmax(q)] == pytest.approx(r, rel=0.01)


def test_band_speeds_cover_the_band_and_the_margin():
    g = jg.band_speeds((5000.0, 9000.0), 300.0, margin_rpm=500.0)
    assert g[0] == 4500.0 and g[-1] == 9500.0 and np.all(np.diff(g) <= 300.0 + 1e-9)
    assert jg.band_speeds((5000.0, 9000.0), 1000.0).tolist() == [5000.0, 6000.0, 7000.0, 8000.0, 9000.0]
    r = jg.band_speeds((3000.0, 12000.0), margin_rpm=500.0, rel_step=0.03)   # geometric
    assert r[0] == pytest.approx(2500.0) and r[-1] == pytest.approx(12500.0)
    assert np.all(r[1:] / r[:-1] <= 1.03 + 1e-12) and r.size == int(np.ceil(np.log(5) / np.log(1.03))) + 1
    with pytest.raises(jg.ParameterError, match="give one of step_rpm"):
        jg.band_speeds((5000.0, 9000.0), 100.0, rel_step=0.03)
    with pytest.raises(jg.ParameterError, match="margin = -1.0 rev/min"):
        jg.band_speeds((5000.0, 9000.0), 100.0, margin_rpm=-1.0)
    with pytest.raises(jg.ParameterError, match=r"band = \(9000.0, 5000.0\) rev/min"):
        jg.band_speeds((9000.0, 5000.0), 100.0)
    with pytest.raises(jg.ParameterError, match="minus the margin must stay above 0"):
        jg.band_speeds((500.0, 9000.0), 100.0, margin_rpm=600.0)


def test_band_margin_keeps_a_resonance_just_outside_the_band_penalised(train_a200):
    """Ripple-only linear response, band 5000-7000 rpm, smooth band peak of q1. Moving Ze so that
    fe = fn1 (at 60 fn1 / Ze) goes from inside the band (6700 rpm) to 300 rpm above its edge
    (7300) halves the objective without a margin, but not with a 600 rpm margin, which drops
    only once the resonance clears the margin (7900). P = the linear rms at the resonance."""
    s = _ripple_only(jg.set_params(train_a200, {"ripple": 0.3, "ze": 12.0}))
    fn1 = float(jg.modes(s).frequencies_hz[0])
    kw = dict(step_rpm=25.0, kind="band-peak", response="linear")
    plain = jg.BandObjective(s, ["ze"], (5000.0, 7000.0), **kw)
    margin = jg.BandObjective(s, ["ze"], (5000.0, 7000.0), margin_rpm=600.0, **kw)
    ratio = {}
    for n_res in (6700.0, 7300.0, 7900.0):
        ze = 60 * fn1 / n_res
        peak = float(jg.linear_response(jg.set_params(s, {"ze": ze}), n_res).rms()[0])
        ratio[n_res] = (plain({"ze": ze}) / peak, margin({"ze": ze}) / peak)
    assert ratio[6700.0][0] > 0.75 and ratio[6700.0][1] > 0.75            # inside: both see it
    assert ratio[7300.0][0] < 0.55                                        # outside: plain drops
    assert ratio[7300.0][1] > 0.75                                        # within the margin: seen
    assert ratio[7900.0][1] < 0.55                                        # past the margin
    v, g = margin.value_and_grad({"ze": 60 * fn1 / 7300.0})
    assert v == pytest.approx(ratio[7300.0][1] * float(jg.linear_response(
        jg.set_params(s, {"ze": 60 * fn1 / 7300.0}), 7300.0).rms()[0]), rel=1e-12)
    h = 1e-5
    fd = (margin({"ze": 60 * fn1 / 7300.0 + h}) - margin({"ze": 60 * fn1 / 7300.0 - h})) / (2 * h)
    assert g["ze"] == pytest.approx(fd, rel=1e-5)
    # the scan helper: both objectives from one profile of the wider grid
    ze = 60 * fn1 / 7300.0
    both = margin.band_and_margin({"ze": ze})
    assert both == pytest.approx((plain({"ze": ze}), margin({"ze": ze})), rel=1e-9)
