"""Design sensitivities: the crown family, named parameters, and automatic derivatives of the
steady objectives against central finite differences (with and without tooth separation)."""

import argparse
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear.analysis import design as design
from jaxgear.analysis import sensitivity as sens
from jaxgear.model.presets import table_mesh

ALL = ("I1", "I23", "I4", "ze", "ripple", "ripple_phase", "b1", "b2", "alpha", "beta", "k1", "k2",
       "kt", "crown")
SCALE_FREE = {"ze": 1.0, "ripple_phase": 1.0, "crown": 1.0}   # unit change for p = 0 or angles


# ---- the crown-scale family ------------------------------------------------------
@pytest.mark.parametrize("s, train", [(0.0, "A"), (1.0, "B"), (2.0, "C")])
def test_crown_family_is_tables_2_and_4_at_a_b_c(s, train):
    """Quadratic Lagrange interpolation through s = 0, 1, 2 reproduces the tables exactly."""
    fam = design.crown_meshes(s)
    for j in range(2):
        got, want = fam[j], table_mesh(train, 200.0, j + 1)
        for f in ("kbar", "dbar"):
            assert float(getattr(got, f)) == pytest.approx(float(getattr(want, f)), rel=1e-13)
        for amp, ph in (("kappa", "phi"), ("delta", "psi"), ("upsilon", "theta")):
            cg = np.asarray(getattr(got, amp)) * np.exp(1j * np.asarray(getattr(got, ph)))
            cw = np.asarray(getattr(want, amp)) * np.exp(1j * np.asarray(getattr(want, ph)))
            np.testing.assert_allclose(cg, cw, rtol=1e-12, atol=1e-12 * np.abs(cw).max() + 1e-30)
    system = design.set_param(jg.paper_train("A", 200.0), "crown", s)
    assert design.crown_of(system) == pytest.approx(s, abs=1e-9)
    assert design.crown_of(jg.paper_train(train, 200.0)) == pytest.approx(s, abs=1e-9)


@pytest.mark.parametrize("s", [0.0, 0.5, 1.0, 1.86, 2.0])
def test_crown_family_derivative_is_the_polynomials(s):
    """The excitation sees a cos p and a sin p, quadratic in s; their derivatives (jacfwd) are
    the polynomials' everywhere on [0, 2]: at s = 0, where train A's unloaded TE is zero and the
    polar form has no derivative, and at s = 1.86, where mesh 1's delta_1 nearly vanishes."""
    dl = np.array([s - 1.5, 2.0 - 2.0 * s, s - 0.5])     # d L_i / ds
    for j in range(2):
        for amp, ph in (("kappa", "phi"), ("delta", "psi"), ("upsilon", "theta")):
            def parts(x):
                c = design.crown_coefficients(x, j)
                return jnp.concatenate([c[amp] * jnp.cos(c[ph]), c[amp] * jnp.sin(c[ph])])
            re, im = design._complex_table(j, amp, ph)
            want = np.concatenate([dl @ re, dl @ im])
            got = np.asarray(jax.jacfwd(parts)(s))
            assert np.all(np.isfinite(got))
            np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)


def test_crown_family_outside_its_data_is_refused():
    a70 = jg.paper_train("A", 70.0)
    with pytest.raises(jg.ParameterError, match="200 N m"):
        design.set_param(a70, "crown", 1.0)
    with pytest.raises(jg.ParameterError, match=r"crown = 2\.5"):
        design.set_param(jg.paper_train("A", 200.0), "crown", 2.5)
    odd = design.set_param(jg.paper_train("A", 200.0), "k1", 7e8)
    with pytest.raises(jg.ParameterError, match="not on the Table 3 crown family"):
        design.crown_of(odd)


# ---- named parameters ------------------------------------------------------------
def test_named_parameters_get_set_round_trip(train_a200):
    s = design.set_param(train_a200, "ripple", 0.3)
    for n in ALL:
        v = float(design.get_param(s, n))
        new = v * 1.1 + (0.05 if n in ("ripple_phase", "crown") else 0.0)
        s2 = design.set_param(s, n, new)
        assert float(design.get_param(s2, n)) == pytest.approx(new, rel=1e-12)
        for m in ALL:
            if m not in (n, "crown") and not (n == "crown" and m in ("k1", "k2")):
                assert float(design.get_param(s2, m)) == float(design.get_param(s, m)), (n, m)
    lo, hi = design.bounds(s, "I1")
    assert (lo, hi) == pytest.approx((0.006, 0.024))
    assert design.bounds(s, "crown") == (0.0, 2.0)


def test_named_parameters_bad_input(train_a200):
    with pytest.raises(jg.ParameterError, match="'I5' is unknown"):
        design.check_names("I1,I5")
    with pytest.raises(jg.ParameterError, match="wrt is empty"):
        design.check_names("")
    with pytest.raises(jg.ParameterError, match="repeated"):
        design.check_names(["I1", "I1"])
    with pytest.raises(jg.ParameterError, match=r"I23 = -0\.1 kg m\^2: must be finite and positive"):
        design.set_param(train_a200, "I23", -0.1)
    with pytest.raises(jg.ParameterError, match="ripple = -0.2"):
        design.set_param(train_a200, "ripple", -0.2)


def test_power_mean_is_a_smooth_max():
    x = jnp.array([1.0, 2.0, 4.0])
    assert float(sens.power_mean(x, 1.0)) == pytest.approx(7 / 3)
    assert float(jnp.mean(x)) < float(sens.power_mean(x, 16.0)) < 4.0
    assert float(sens.power_mean(x, 400.0)) == pytest.approx(4.0, rel=3e-3)


# ---- autodiff against finite differences -------------------------------------------
@pytest.fixture(scope="module")
def points():
    """Train B (crown s = 1, inside the family's range) at 200 N m, That = 0.3, Ze = 12, on the
    3-DOF model (every parameter, kt included, enters it), smoothed backlash, at 6500 rpm:
    the up sweep's lower branch (no separation) and the down sweep's upper branch (mesh 1
    separates, single-sided); and with b1 = b2 = 8 um the upper branch reaches the coast flank
    (double-sided impacts), where the backlash itself matters."""
    model = sens.gradient_model("3dof")
    grid = np.arange(5500.0, 8001.0, 100.0)
    out = {}
    base = jg.paper_train("B", 200.0, ripple=0.3, ze=12.0)
    small_b = design.set_params(base, {"b1": 8e-6, "b2": 8e-6})
    windows = sens.gradient_windows(base, grid)
    for label, system in (("", base), ("small backlash ", small_b)):
        starts = sens.starts_from_sweep(system, model, grid, "both", at=6500.0)
        for i, branch in enumerate(("up", "down")):
            obj = sens.make_objective("rms", system, model, starts=starts.select(i), windows=windows)
            out[label + branch] = (system, obj)
    return out


def _normalised(system, value, grads):
    """dJ/dp * u / J with u = |p| (or 1 for angles, orders, and p = 0)."""
    out = {}
    for n, g in grads.items():
        p = abs(float(design.get_param(system, n)))
        out[n] = g * (SCALE_FREE.get(n, p) if p == 0 or n in SCALE_FREE else p) / value
    return out


@pytest.mark.parametrize("point, expect_sep, names", [
    ("up", False, ALL),
    ("down", True, ALL),
    ("small backlash down", True, ("b1", "b2", "I1", "ze")),
])
def test_autodiff_matches_central_differences(points, point, expect_sep, names):
    """Reverse-mode derivatives of the rms of q1 within 2% of central differences (h = 1e-4
    relative, 1e-4 absolute for ze, phase, crown) for every parameter; a derivative that is
    zero in steady state (b_j while mesh j stays on its drive flank, the ripple phase of a
    linear response) is zero in both to 1e-5 of J per unit change."""
    system, obj = points[point]
    ok, why = sens.exact_is_smooth(obj, system)
    assert ok is (not expect_sep), why
    value, ad = sens.value_and_gradient(obj, system, names)
    fd = sens.finite_differences(obj, system, names, rel_step=1e-4)
    nad, nfd = _normalised(system, value, ad), _normalised(system, value, fd)
    significant = 0
    for n in names:
        if abs(nfd[n]) > 1e-3:
            significant += 1
            assert ad[n] == pytest.approx(fd[n], rel=0.02), (n, ad[n], fd[n])
        else:
            assert abs(nad[n] - nfd[n]) < 1e-5, (n, nad[n], nfd[n])
    assert significant >= (10 if len(names) > 5 else 3)
    if point.startswith("small"):
        r = sens._response(obj, system)
        assert float(r.min_relative[0, 0]) < -float(system.half_backlash[0])   # coast flank reached
        assert abs(nfd["b1"]) > 0.1


def test_exact_backlash_forward_mode_where_no_mesh_separates(train_a200):
    """Exact law, forward mode, off resonance from the equilibrium (both meshes stay loaded):
    the derivatives equal central differences, and the smoothed law's (1 um, reverse mode)
    within 1%."""
    s = design.set_param(train_a200, "ripple", 0.3)
    names = ("I1", "I23", "ze", "ripple", "k1", "alpha")
    kw = dict(branch="equilibrium", windows=sens.gradient_windows(s, [5000.0]))
    exact = sens.make_objective("rms", s, jg.make_model("nti", "exact"), [5000.0], **kw)
    v, g = sens.value_and_gradient(exact, s, names, mode="forward")
    fd = sens.finite_differences(exact, s, names)
    smooth = sens.make_objective("rms", s, sens.gradient_model(), [5000.0], **kw)
    vs, gs = sens.value_and_gradient(smooth, s, names, mode="reverse")
    assert vs == pytest.approx(v, rel=1e-3)
    for n in names:
        assert g[n] == pytest.approx(fd[n], rel=1e-4), n
        assert gs[n] == pytest.approx(g[n], rel=0.01), n


def test_exact_backlash_refused_across_separation(points):
    system, obj = points["down"]
    exact = sens.Objective(kind="rms", model=jg.make_model("3dof", "exact"), starts=obj.starts,
                           windows=obj.windows)
    with pytest.raises(jg.ParameterError, match="mesh 1 separates at 6500 rpm"):
        sens.value_and_gradient(exact, system, ["I1"], mode="forward")


# ---- band objectives and the command line -------------------------------------------
def _cli(argv):
    from jaxgear.cli import app as cli
    from jaxgear.cli.sensitivity import add_sensitivity_command

    p = argparse.ArgumentParser(prog="jaxgear")
    add_sensitivity_command(p.add_subparsers(dest="command", required=True), cli._common)
    return p.parse_args(argv)


@pytest.mark.parametrize("objective", ["band-rms", "force-peak"])
def test_band_objectives_by_the_command_line(objective, capsys):
    """``jaxgear sensitivity`` JSON: objective, gradient, elasticity; band objectives across
    the fe = fn1 jump (separation in the band), up and down branches, within 2% of FD."""
    args = _cli(["sensitivity", "--train", "A", "--torque", "200", "--ripple", "0.3", "--ze", "12",
                 "--rpm", "6000:7400:200", "--branch", "both", "--objective", objective,
                 "--wrt", "I1,I23,ze,ripple", "--check-fd", "--json"])
    assert args.func(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"objective", "gradient", "elasticity"}
    assert out["separation"] is True and out["unit"] == ("-" if objective == "force-peak" else "m")
    for n in ("I1", "I23", "ze", "ripple"):
        assert out["fd_relative_difference"][n] < 0.02, (n, out)
        assert out["elasticity"][n] == pytest.approx(
            out["values"][n] * out["gradient"][n] / out["objective"])
    if objective == "force-peak":
        assert 1.5 < out["objective"] < 4.0


@pytest.mark.parametrize("argv, match", [
    (["--wrt", "I1,Izz"], "'Izz' is unknown"),
    (["--objective", "peak"], "objective = 'peak' is unknown"),
    (["--rpm", "9000:5000:100"], "need start <= stop"),
    (["--rpm", ","], "rpm is empty"),
    (["--objective", "rms"], "one speed"),
    (["--wrt", "kt"], "3-DOF model only"),
    (["--torque", "70", "--wrt", "crown"], "200 N m"),
    (["--coordinate", "3"], "--coordinate 3: choose a coordinate"),
])
def test_command_line_bad_input(argv, match):
    args = _cli(["sensitivity", "--train", "A", "--ripple", "0.3"] + argv)
    with pytest.raises(jg.ParameterError, match=match):
        args.func(args)


def test_non_finite_objective_raises(train_a200):
    """A run that blows up (RK4 at 4 steps per mesh period, the windows of the nominal
    design, against a 1e12 N/m mesh: h w ~ 20, far past RK4's stability limit of 2.8; as
    when an optimiser moves the stiffness after the windows were chosen) raises SolverError
    instead of returning NaN."""
    w = sens.gradient_windows(design.set_params(train_a200, {"ripple": 0.1}), [9000.0], steps_per_cycle=4)
    s = design.set_params(train_a200, {"ripple": 0.1, "k1": 1e12})
    obj = sens.make_objective("rms", s, sens.gradient_model(), [9000.0], branch="equilibrium", windows=w)
    with pytest.raises(jg.SolverError, match="non-finite"):
        sens.evaluate(obj, s)
    with pytest.raises(jg.SolverError, match="non-finite"):
        sens.value_and_gradient(obj, s, ["I1"])


def test_tooth_modifications_through_the_contact_model(capsys):
    """``--excitation ltca``: derivatives with respect to the physical modifications (profile and
    lead crown, tip relief; the contact model's implicit load sharing inside the objective)
    and an inertia, within 0.1% of central differences (h = 0.01 nm: the default contact
    model's response bends sharply where a slice enters contact, FD_MODIFICATION_M)."""
    from jaxgear.cli import app as cli

    args = cli._parser().parse_args(
        ["sensitivity", "--train", "B", "--ripple", "0.3", "--rpm", "6000:7000:500", "--excitation",
         "ltca", "--tip-relief", "5", "--wrt", "profile_crown1,lead_crown2,tip_relief1,I1",
         "--check-fd", "--json"])
    assert args.func(args) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["values"]["lead_crown2"] == pytest.approx(7e-6)
    for n in ("profile_crown1", "lead_crown2", "tip_relief1", "I1"):
        assert out["fd_relative_difference"][n] < 1e-3, (n, out)
    assert abs(out["elasticity"]["lead_crown2"]) > 0.01


@pytest.mark.parametrize("argv, match", [
    (["--wrt", "profile_crown1"], "add --excitation ltca"),
    (["--excitation", "ltca", "--wrt", "k1"], "not a free parameter"),
    (["--excitation", "ltca", "--wrt", "lead_crown3"], "'lead_crown3' is unknown"),
    (["--excitation", "ltca", "--wrt", "tip_relief1", "--check-fd"], "cannot go negative"),
])
def test_contact_model_parameters_bad_input(argv, match, monkeypatch):
    """Refused before any run: the start states' sweep is never reached."""
    from jaxgear.analysis import sensitivity as S
    from jaxgear.cli import app as cli

    def no_work(*a, **k):
        raise AssertionError("the command started its work before refusing its input")

    monkeypatch.setattr(S, "make_objective", no_work)
    args = cli._parser().parse_args(["sensitivity", "--train", "A", "--ripple", "0.3",
                                     "--rpm", "6000,7000"] + argv)
    with pytest.raises(jg.ParameterError, match=match):
        args.func(args)


def test_command_line_out_writes_json_and_chart(tmp_path, capsys):
    """``--out DIR``: sensitivity.json (the printed payload) and sensitivity.png; a run that
    fails on its input writes nothing."""
    args = _cli(["sensitivity", "--train", "A", "--ripple", "0.3", "--rpm", "5000,9000", "--branch",
                 "equilibrium", "--wrt", "I1,ripple", "--json", "--out", str(tmp_path / "a")])
    assert args.func(args) == 0
    printed = json.loads(capsys.readouterr().out)
    assert json.loads((tmp_path / "a" / "sensitivity.json").read_text()) == printed
    assert (tmp_path / "a" / "sensitivity.png").stat().st_size > 1000
    bad = _cli(["sensitivity", "--train", "A", "--ripple", "0.3", "--rpm", "5000", "--wrt", "I9",
                "--out", str(tmp_path / "b")])
    with pytest.raises(jg.ParameterError):
        bad.func(bad)
    assert not (tmp_path / "b").exists()


def test_check_profile_finds_a_wrong_derivative(train_a200):
    """``check_profile`` compares a profile's derivatives with central differences: the
    forward-mode ones agree (1e-4), a derivative off by 10% is reported as 0.1 (the check can
    fail), and ``leaves_drive_flank`` is False off resonance from the equilibrium (q1 stays
    above b1)."""
    s = design.set_param(train_a200, "ripple", 0.3)
    rpm = [5000.0, 8000.0]
    w = sens.gradient_windows(s, rpm)
    rms, drms, obj = sens.sensitivity_profile(s, sens.gradient_model(), rpm, ["I1", "ze"],
                                              branch="equilibrium", windows=w)
    chk = jg.check_profile(obj, s, ["I1", "ze"], drms, at=[8000.0])
    assert chk["rpm"].tolist() == [8000.0] and chk["branch"] == ["equilibrium"]
    assert chk["worst"] < 1e-4
    wrong = {"I1": drms["I1"] * 1.1, "ze": drms["ze"]}
    bad = jg.check_profile(obj, s, ["I1", "ze"], wrong, at=[8000.0])
    assert bad["relative_difference"]["I1"][0] == pytest.approx(0.1, rel=1e-3)
    sep = jg.leaves_drive_flank(obj, s)
    with pytest.warns(DeprecationWarning, match="use jaxgear.leaves_drive_flank"):
        assert jg.separation is jg.leaves_drive_flank         # the former name still works
    r = sens.steady_response(s, obj.model, obj.starts, obj.windows)
    np.testing.assert_array_equal(sep, np.asarray(r.min_relative) < np.asarray(s.half_backlash))
    assert sep.shape == (2, 2) and not sep.any()
    with pytest.raises(jg.ParameterError, match=r"at = \[6000.0\] rev/min"):
        jg.check_profile(obj, s, ["I1"], drms, at=[6000.0])


def test_get_params_returns_numpy_float64(train_a200):
    """Results are NumPy float64 (they print and serialise as numbers) and feed back unchanged."""
    p = jg.get_params(train_a200, "I1,ze,b1,crown")
    assert all(type(v) is np.float64 for v in p.values())
    assert p == {"I1": 0.012, "ze": float(train_a200.motor.ze), "b1": float(train_a200.half_backlash[0]),
                 "crown": 0.0}
    assert jg.get_params(jg.set_params(train_a200, p), list(p)) == p
