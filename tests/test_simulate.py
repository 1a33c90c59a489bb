"""Time simulation: equilibrium, the linear frequency-domain limit, model agreement,
smoothing convergence, accuracy at contact changes, and failures that must raise."""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest
from _helpers import quiet

import jaxgear as jg


@pytest.mark.parametrize("name", ["nti", "ntv", "3dof"])
def test_static_equilibrium_is_reached(train_a200, name):
    """At constant torque a perturbed state settles to F = (T/r1, T r2/(r1 r3)) and q - b = dbar."""
    s = quiet(train_a200)
    if name == "3dof":
        s = eqx.tree_at(lambda s: (s.alpha, s.beta), s, (400.0, 2e-6))  # settle the 45 Hz mode too
    model = jg.make_model(name)
    y0 = jg.static_equilibrium(model, s)
    y0 = y0.at[0].add(2e-6).at[1].add(-1e-6)
    h = jg.simulate(s, model, 6000.0, 0.12 if name == "3dof" else 0.08, y0=y0)
    r1, r2, r3, _ = np.asarray(s.radii)
    np.testing.assert_allclose(np.asarray(h.force[-1]), [200 / r1, 200 * r2 / (r1 * r3)], rtol=1e-6)
    np.testing.assert_allclose(np.asarray(h.q[-1, :2] - s.half_backlash) * 1e6, [10.41, 21.98], rtol=1e-6)
    if name == "3dof":
        assert float(h.q[-1, 2]) == pytest.approx(float(s.output_torque() / s.kt), rel=1e-6)


@pytest.mark.parametrize("rpm", [4000.0, 7000.0, 12000.0, 20000.0])
@pytest.mark.parametrize("name, dof", [("nti", 2), ("3dof", 3)])
def test_time_simulation_matches_frequency_domain(train_a200, rpm, name, dof):
    """Ripple 0.1, no separations: the time integration equals harmonic superposition."""
    s = eqx.tree_at(lambda s: s.motor.ripple, train_a200, jnp.array([0.1]))
    model = jg.make_model(name, stiffness="mean")
    h = jg.simulate(s, model, rpm, 0.06)
    m = np.asarray(h.t >= 0.03)
    assert np.all(np.asarray(h.contact_state)[m] == 1)
    q = np.asarray(h.q)[m, :2]
    ql = np.asarray(jg.linear_response(s, rpm, dof)(h.t[m]))[:, :2]
    rs, rl = q.std(0), ql.std(0)
    np.testing.assert_allclose(rs, rl, rtol=0.01)
    # and not only in rms: sample by sample within 1% of the vibration amplitude
    assert np.max(np.abs(q - ql)) < 0.01 * np.max(np.abs(ql - ql.mean(0)))


def test_linear_rms_formula_matches_long_window(train_a200):
    """sqrt(sum |X|^2 / 2) is the long-time rms of the harmonic sum."""
    s = eqx.tree_at(lambda s: s.motor.ripple, train_a200, jnp.array([0.1]))
    lr = jg.linear_response(s, 9000.0, 2)
    t = jnp.arange(0, 2.0, 1e-5)
    q = np.asarray(lr(t))
    np.testing.assert_allclose(q.std(0), np.asarray(lr.rms()), rtol=2e-3)


def test_ntv_and_nti_agree(train_a200):
    """Paper Sec. 2.2: NTV and NTI agree for these helical meshes (kappa/kbar ~ 2%)."""
    s = eqx.tree_at(lambda s: s.motor.ripple, train_a200, jnp.array([0.3]))
    out = {}
    for name in ("nti", "ntv"):
        h = jg.simulate(s, jg.make_model(name), 6150.0, 0.08)
        out[name] = np.asarray(jg.steady_metrics(h)["rms_um"])
    np.testing.assert_allclose(out["ntv"], out["nti"], rtol=0.02)


@pytest.fixture(scope="module")
def impacting():
    """Ripple 0.6 at 7000 rpm: mesh 1 separates every ripple period (SSI)."""
    s = eqx.tree_at(lambda s: s.motor.ripple, jg.paper_train("A", 200.0), jnp.array([0.6]))
    return s, 7000.0, 0.05


def test_impacting_case_separates(impacting):
    s, rpm, dur = impacting
    m = jg.steady_metrics(jg.simulate(s, jg.make_model("nti"), rpm, dur))
    assert m["motion"] == ["SSI", "NI"]
    assert 0.1 < m["separated_fraction"][0] < 0.9


def test_smooth_backlash_converges_to_exact(impacting):
    s, rpm, dur = impacting
    ref = np.asarray(jg.steady_metrics(jg.simulate(s, jg.make_model("nti"), rpm, dur))["rms_um"])
    errs = []
    for w in (2e-6, 0.5e-6, 0.125e-6):
        h = jg.simulate(s, jg.make_model("nti", "smooth", width=w), rpm, dur)
        errs.append(np.max(np.abs(np.asarray(jg.steady_metrics(h)["rms_um"]) / ref - 1)))
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 2e-3


def test_smooth_law_derivatives_are_those_of_its_formula():
    """The smoothed law's hand-written derivative rule (one rule for g and h in the two
    sigmoids) against autodiff of the softplus/sigmoid formula itself: first derivatives
    in x, b and the width to rounding, and the second derivative in x."""
    import jax

    from jaxgear.model.forcelaw import SmoothBacklash

    def formula(x, b, w):
        a, c = (x - b) / w, -(x + b) / w
        return (w * (jax.nn.softplus(a) - jax.nn.softplus(c)), jax.nn.sigmoid(a) + jax.nn.sigmoid(c))

    def law(x, b, w):
        m = SmoothBacklash(width=w)
        return m.gap(x, b), m.contact(x, b)

    x = jnp.array([-3e-6, -1.1e-6, -0.9e-6, 0.0, 1.05e-6, 4e-6])
    b, w = 1e-6, 0.25e-6
    for out in range(2):
        for arg in range(3):
            got = jax.jacfwd(lambda *p: law(*p)[out], argnums=arg)(x, b, w)
            want = jax.jacfwd(lambda *p: formula(*p)[out], argnums=arg)(x, b, w)
            np.testing.assert_allclose(np.asarray(got), np.asarray(want), rtol=1e-12,
                                       atol=1e-14 * float(jnp.max(jnp.abs(want))))
            rev = jax.grad(lambda *p: jnp.sum(law(*p)[out]), argnums=arg)(x, b, w)
            np.testing.assert_allclose(np.asarray(rev), np.asarray(want).sum(0) if arg else np.diag(np.asarray(want)),
                                       rtol=1e-12, atol=1e-14 * float(jnp.max(jnp.abs(want))))
    second = jax.vmap(jax.grad(jax.grad(lambda y: law(y, b, w)[0])))(x)
    want2 = jax.vmap(jax.grad(jax.grad(lambda y: formula(y, b, w)[0])))(x)
    np.testing.assert_allclose(np.asarray(second), np.asarray(want2), rtol=1e-9, atol=1e-6 / w)


@pytest.mark.parametrize("law_name", ["smooth", "exact"])
@pytest.mark.parametrize("damp_all", [False, True])
def test_mesh_force_derivatives_are_those_of_its_formula(law_name, damp_all):
    """The mesh force's derivative rule (in the law's slopes) against autodiff of
    ``F = k g(x) + c h(x) r`` written out: forward and reverse derivatives in each of x, r,
    k, c, b and the smoothing width, and the second derivative in x, to rounding."""
    import jax

    from jaxgear.model.forcelaw import ExactBacklash, SmoothBacklash, mesh_force

    def make(w):
        return SmoothBacklash(width=w) if law_name == "smooth" else ExactBacklash()

    def formula(x, r, k, c, b, w):
        law = make(w)
        if law_name == "smooth":
            a, e = (x - b) / w, -(x + b) / w
            g, h = w * (jax.nn.softplus(a) - jax.nn.softplus(e)), jax.nn.sigmoid(a) + jax.nn.sigmoid(e)
        else:
            g, h = jnp.where(x > b, x - b, jnp.where(x < -b, x + b, 0.0 * x)), (jnp.abs(x) > b) * 1.0
        del law
        return k * g + c * (1.0 if damp_all else h) * r

    def force(x, r, k, c, b, w):
        return mesh_force(make(w), x, r, k, c, b, damp_all)

    x = jnp.array([-3e-6, -1.1e-6, -0.93e-6, 0.1e-6, 1.05e-6, 4e-6])
    args = (x, jnp.linspace(-0.02, 0.03, 6), jnp.full(6, 6.7e8), jnp.full(6, 2.0e3), 1e-6, 0.25e-6)
    for arg in range(6 if law_name == "smooth" else 5):
        got = jax.jacfwd(force, argnums=arg)(*args)
        want = jax.jacfwd(formula, argnums=arg)(*args)
        scale = float(jnp.max(jnp.abs(want)))
        np.testing.assert_allclose(np.asarray(got), np.asarray(want), rtol=1e-12, atol=1e-14 * scale)
        rev = jax.grad(lambda *p: jnp.sum(force(*p)), argnums=arg)(*args)
        np.testing.assert_allclose(np.asarray(rev), np.asarray(want).sum(0), rtol=1e-12, atol=1e-14 * scale)
    second = jax.vmap(jax.grad(jax.grad(lambda y, *p: force(y, *p)), argnums=0), in_axes=(0, 0, 0, 0, None, None))(*args)
    want2 = jax.vmap(jax.grad(jax.grad(lambda y, *p: formula(y, *p)), argnums=0), in_axes=(0, 0, 0, 0, None, None))(*args)
    np.testing.assert_allclose(np.asarray(second), np.asarray(want2), rtol=1e-9, atol=1e-9 * float(jnp.max(jnp.abs(want2))) + 1e-30)


def test_exact_backlash_accuracy_through_contact_changes(impacting):
    """Adaptive steps through the kinks: cutting rtol 100x changes the rms by < 1e-4."""
    s, rpm, dur = impacting
    m = jg.make_model("nti")
    a = np.asarray(jg.steady_metrics(jg.simulate(s, m, rpm, dur, rtol=1e-8, atol=1e-8))["rms_um"])
    b = np.asarray(jg.steady_metrics(jg.simulate(s, m, rpm, dur, rtol=1e-10, atol=1e-10))["rms_um"])
    np.testing.assert_allclose(a, b, rtol=1e-4)


def test_max_steps_raises(train_a200):
    with pytest.raises(jg.SolverError, match="max_steps"):
        jg.simulate(train_a200, jg.make_model("nti"), 6000.0, 0.01, max_steps=50)


@pytest.mark.parametrize("kwargs, needle", [
    (dict(rpm=-100.0, duration=0.01), "rpm = -100.0"),
    (dict(rpm=float("nan"), duration=0.01), "rpm = nan"),
    (dict(rpm=6000.0, duration=0.0), "duration = 0.0"),
])
def test_bad_run_arguments(train_a200, kwargs, needle):
    with pytest.raises(jg.ParameterError) as err:
        jg.simulate(train_a200, jg.make_model("nti"), **kwargs)
    assert needle in str(err.value)


def test_bad_initial_state(train_a200):
    with pytest.raises(jg.ParameterError, match="y0"):
        jg.simulate(train_a200, jg.make_model("nti"), 6000.0, 0.01, y0=jnp.full(4, jnp.nan))
    with pytest.raises(jg.ParameterError, match="shape"):
        jg.simulate(train_a200, jg.make_model("3dof"), 6000.0, 0.01, y0=jnp.zeros(4))


def test_model_names_are_checked():
    with pytest.raises(ValueError, match="model = 'nit'"):
        jg.make_model("nit")
    with pytest.raises(ValueError, match="backlash = 'soft'"):
        jg.make_model("nti", "soft")
    with pytest.raises(jg.ParameterError, match="width = -1e-06"):
        jg.SmoothBacklash(width=-1e-6)


def test_regen_equilibrium_on_the_coast_flank(train_a200):
    """Constant regen torque (reversal before t = 0): the coast-flank equilibrium holds
    F = -(T/r1, T r2/(r1 r3)) with the same excitation e_j as in drive (docs/model.md 4)."""
    s = quiet(train_a200)
    s = eqx.tree_at(lambda s: (s.motor.regen_torque, s.motor.t_star, s.alpha, s.beta), s,
                    (-200.0, -1.0, 400.0, 2e-6))
    model = jg.make_model("3dof")
    y0 = jg.static_equilibrium(model, s)
    assert float(y0[0]) < -float(s.half_backlash[0])
    h = jg.simulate(s, model, 6000.0, 0.1, y0=y0.at[0].add(-1e-6))
    r1, r2, r3, _ = np.asarray(s.radii)
    np.testing.assert_allclose(np.asarray(h.force[-1]), [-200 / r1, -200 * r2 / (r1 * r3)], rtol=1e-6)
    regen = eqx.tree_at(lambda s: (s.motor.regen_torque, s.motor.t_star), train_a200, (-200.0, -1.0))
    for t in (0.0, 0.0123):
        a = jg.mesh_state(model, train_a200, t, jnp.zeros(6), 600.0).relative
        b = jg.mesh_state(model, regen, t, jnp.zeros(6), 600.0).relative
        np.testing.assert_allclose(np.asarray(b), np.asarray(a), rtol=1e-12)


def test_a_record_that_cannot_fit_is_refused_up_front(train_a200):
    """duration = 1e6 s at 5000 rpm: 64 samples per mesh period (Z1 = 20) x 13 saved values
    x 8 bytes is about 11 TB; refused before any work, naming what would fit."""
    from jaxgear.analysis import simulate as sim

    model = jg.make_model("nti")
    rate = sim.default_sample_rate(train_a200, 5000.0)
    assert rate == pytest.approx(64 * 20 * 5000 / 60)
    want = (1e6 * rate + 1) * 13 * 8
    with pytest.raises(jg.ParameterError) as e:
        jg.simulate(train_a200, model, 5000.0, 1e6)
    msg = str(e.value)
    assert "duration = 1e+06 s" in msg and "2 GiB" in msg and f"{want / 1e12:.3g} TB" in msg
    fits = float(msg.split("at most ")[1].split(" s")[0])
    assert fits == pytest.approx(2 * 1024**3 / (13 * 8) / rate, rel=1e-2)


def test_the_duration_said_to_fit_does_fit(train_a200, monkeypatch):
    """With the limit at 1 MB, the duration the message offers runs, and its saved arrays
    take no more than the estimate; 10% longer is refused."""
    from jaxgear.analysis import simulate as sim

    monkeypatch.setattr(sim, "MAX_RECORD_BYTES", 1e6)
    model = jg.make_model("nti")
    with pytest.raises(jg.ParameterError) as e:
        jg.simulate(train_a200, model, 5000.0, 1.0)
    fits = float(str(e.value).split("at most ")[1].split(" s")[0])
    h = jg.simulate(train_a200, model, 5000.0, fits)
    saved = sum(np.asarray(x).nbytes for x in (h.t, h.q, h.qd, h.force, h.relative, h.shaft_torque))
    assert saved <= sim.record_bytes(fits, sim.default_sample_rate(train_a200, 5000.0), 2, 2) <= 1e6
    with pytest.raises(jg.ParameterError, match="at most"):
        jg.simulate(train_a200, model, 5000.0, 1.1 * fits)
