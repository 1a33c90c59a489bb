"""One validation for every way a value arrives, and the physical ranges (docs/model.md,
section 6, "Validity ranges").

Routes: a command-line option (``--ripple X`` becomes the override ``ripple=X``),
``--set NAME=VALUE``, a config file (paper form and graph form), a constructor, and
``eqx.tree_at`` followed by ``validate`` / ``set_value`` / ``set_params``. The same bad
value must give the same ParameterError, naming the field, the value and the unit.
"""

import math
import re

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear import config as cfg
from jaxgear._errors import MAX_SPEED_RPM, ParameterError, check_positive, check_speed
from jaxgear.cli import main
from jaxgear.examples import example_toml
from jaxgear.model.excitation import motor_torque
from jaxgear.model.graph import _unit_mesh_forces, paper_graph
from jaxgear.model.params import Drivetrain, Motor, validate
from jaxgear.model.paths import set_value
from jaxgear.model.presets import paper_radii, paper_train


def _motor_edit(system, **values):
    """``system`` with motor fields replaced by eqx.tree_at (no checks run)."""
    names = tuple(values)
    vals = tuple(jnp.atleast_1d(jnp.asarray(v, float)) if n in ("ripple", "ripple_phase")
                 else v for n, v in values.items())
    return eqx.tree_at(lambda s: tuple(getattr(s.motor, n) for n in names), system, vals)


def _api(system, **values):
    """Build ``system`` again through the constructors with the motor fields replaced."""
    m = system.motor
    kw = dict(torque=m.torque, ripple=m.ripple, ze=m.ze, ripple_phase=m.ripple_phase,
              regen_torque=m.regen_torque, t_star=m.t_star, ramp=m.ramp)
    kw.update(values)
    if "ripple" in values and "ripple_phase" not in values:
        kw["ripple_phase"] = None
    if "torque" in values and "regen_torque" not in values:
        kw["regen_torque"] = None
    motor = Motor(**kw)
    return Drivetrain(system.I1, system.I23, system.I4, system.radii, system.half_backlash,
                      system.meshes, motor, system.kt, system.alpha, system.beta, system.teeth)


def _paper_text(system, **values):
    d = cfg.system_to_dict(system)
    for k, v in values.items():
        d["motor"][k] = [v] if k == "ripple" else v
    return cfg.to_toml(d)


def _graph_text(system, **values):
    text = cfg.graph_to_toml(paper_graph(system))
    for k, v in values.items():
        new = f"{k} = [{v!r}]" if k == "ripple" else f"{k} = {v!r}"
        text, n = re.subn(rf"^{k} = [^#\n]*", new, text, count=1, flags=re.M)
        assert n == 1
    return text


def _error(fn):
    with pytest.raises(ParameterError) as err:
        fn()
    return str(err.value)


def _cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


#: (short name, value, the start every route's message shares)
BAD = [
    ("ripple", 50.0, "motor.ripple = 50.0: must lie in [0, 1]"),
    ("torque", 1e9, "motor.torque = 1000000000.0 N m: outside the torques"),
    ("torque", -200.0, "motor.torque = -200.0 N m: it loads"),
]


@pytest.mark.parametrize("name, value, start", BAD)
def test_every_route_gives_the_same_error(train_a200, capsys, name, value, start):
    s, g = train_a200, paper_graph(train_a200)
    api = _error(lambda: _api(s, **{name: value}))
    assert api.startswith(start)
    dotted = "motor.ripple.1" if name == "ripple" else f"motor.{name}"
    routes = {
        "option-equivalent override": lambda: cfg.apply_overrides(s, [f"{name}={value!r}"]),
        "dotted --set": lambda: cfg.apply_overrides(s, [f"{dotted}={value!r}"]),
        "paper-form file": lambda: cfg.parse_config(_paper_text(s, **{name: value})),
        "graph-form file": lambda: cfg.parse_config(_graph_text(s, **{name: value})),
        "tree_at + validate": lambda: validate(_motor_edit(s, **{name: value})),
        "graph tree_at + validate": lambda: validate(_motor_edit(g, **{name: value})),
        "set_value": lambda: set_value(g, name, value),
        "--set on a graph": lambda: cfg.apply_overrides(g, [f"{name}={value!r}"]),
        "set_params on a graph": lambda: jg.set_params(g, {dotted: value}),
    }
    for route, fn in routes.items():
        assert _error(fn) == api, route
    # the command line: --ripple is an option, torque only via --set (--torque picks tables)
    argv = (["--ripple", repr(value)] if name == "ripple" else ["--set", f"{name}={value!r}"])
    code, out, err = _cli(capsys, "sweep", *argv, "--rpm", "4000")
    assert (code, out) == (2, "")
    assert err == f"jaxgear sweep: error: {api}\n"


def test_set_params_on_the_drivetrain_checks_ranges(train_a200):
    with pytest.raises(ParameterError, match=r"motor\.ripple = 50\.0"):
        jg.set_params(train_a200, {"ripple": 50.0})


def test_a_dotted_name_on_the_drivetrain_is_refused_not_misread(train_a200, capsys):
    """A graph's dotted name on the paper's built-in train (which has short names): reading
    it returned the crown's value and setting it ended in a KeyError; both refuse it, and
    ``sensitivity --wrt`` says so before any run, in one line. On the same train as a graph
    the name reads the mesh's kbar (the paper's 668 N/um)."""
    for fn in (lambda: jg.get_params(train_a200, ["mesh.m1.kbar"]),
               lambda: jg.set_params(train_a200, {"mesh.m1.kbar": 7e8})):
        with pytest.raises(ParameterError, match=r"'mesh\.m1\.kbar': a dotted name addresses a graph"):
            fn()
    assert float(jg.get_params(paper_graph(train_a200), ["mesh.m1.kbar"])["mesh.m1.kbar"]) == pytest.approx(668e6)
    code, out, err = _cli(capsys, "sensitivity", "--train", "A", "--rpm", "5000,9000",
                          "--wrt", "I1,mesh.m1.kbar")
    assert (code, out) == (2, "") and err.count("\n") == 1 and "takes I1, I23" in err


def test_a_tree_at_edit_is_caught_by_the_next_set(train_a200):
    """eqx.tree_at skips the checks; the next checked edit validates the whole train."""
    g = _motor_edit(paper_graph(train_a200), torque=1e9)
    for fn in (lambda: set_value(g, "body.g1.inertia", 0.013),
               lambda: jg.set_params(g, {"body.g1.inertia": 0.013}),
               lambda: cfg.apply_overrides(g, ["I1=0.013"])):
        msg = _error(fn)
        assert "motor.torque = 1000000000.0 N m" in msg and "mesh.m1" in msg


def test_cli_set_torque_1e9_exits_2_with_one_line(capsys):
    code, out, err = _cli(capsys, "sweep", "--set", "torque=1e9", "--rpm", "4000")
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "motor.torque = 1000000000.0 N m" in err
    assert "100 to 400 N m" in err          # 0.5x-2x the 200 N m the tables were computed at


# ---- ripple ------------------------------------------------------------------------------
@pytest.mark.parametrize("ripple, ok", [(0.0, True), (0.3, True), (1.0, True), (1.0001, False),
                                        (50.0, False), (-0.1, False), (float("nan"), False)])
def test_ripple_ratio_range(ripple, ok):
    if ok:
        assert float(Motor(200.0, ripple=ripple).ripple[0]) == ripple
    else:
        assert _error(lambda: Motor(200.0, ripple=ripple)).startswith(f"motor.ripple = {ripple!r}")


@pytest.mark.parametrize("ripple, phase", [([0.9, 0.3], [0.0, 0.0]), ([0.6, 0.6], [0.0, 1.5]),
                                           ([0.5, 0.5], [0.0, 0.0]), ([0.7, 0.5], [0.0, -1.3]),
                                           ([0.2, 0.9, 0.3], [0.0, 0.4, 2.0])])
def test_ripple_harmonics_refused_exactly_when_the_torque_reverses(ripple, phase):
    """Against the model's own motor torque Te(t) over one ripple period (Eq. 1)."""
    free = eqx.tree_at(lambda m: (m.ripple, m.ripple_phase), Motor(200.0, ripple=[0.0] * len(ripple)),
                       (jnp.asarray(ripple), jnp.asarray(phase)))
    w1 = 2 * math.pi * 6000 / 60
    t = jnp.linspace(0.0, 2 * math.pi / (12.0 * w1), 20001)
    reverses = float(jnp.min(jax.vmap(lambda x: motor_torque(free, x, w1))(t))) < 0
    if reverses:
        assert _error(lambda: Motor(200.0, ripple=ripple, ripple_phase=phase)).startswith("motor.ripple")
    else:
        Motor(200.0, ripple=ripple, ripple_phase=phase)


# ---- motor torque against the tables -----------------------------------------------------
@pytest.mark.parametrize("torque, ok", [(200.0, True), (150.0, True), (100.5, True), (399.5, True),
                                        (99.5, False), (400.5, False), (1e9, False), (-200.0, False)])
def test_torque_band_of_the_200_nm_tables(train_a200, torque, ok):
    """The 200 N m tables hold for 0.5x-2x their load: 100 to 400 N m, drive flank."""
    if ok:
        assert float(_api(train_a200, torque=torque).motor.torque) == torque
        assert float(cfg.apply_overrides(train_a200, [f"torque={torque}"]).motor.torque) == torque
    else:
        msg = _error(lambda: _api(train_a200, torque=torque))
        assert msg.startswith(f"motor.torque = {torque!r} N m") and "100 to 400 N m" in msg


def test_torque_70_with_the_70_nm_tables(train_a70):
    assert float(train_a70.motor.torque) == 70.0
    assert float(validate(train_a70).motor.torque) == 70.0
    assert "35 to 140 N m" in _error(lambda: _api(train_a70, torque=200.0))


def test_band_follows_the_mesh_loads(train_a200):
    """The band is 0.5x-2x the torque at which Fbar_1 = T/r1 equals mesh 1's load."""
    r1 = paper_radii()[0]
    t_tab = float(train_a200.meshes[0].load) * r1
    assert t_tab == pytest.approx(200.0, rel=1e-12)
    _api(train_a200, torque=0.5 * t_tab * (1 + 1e-9))
    assert _error(lambda: _api(train_a200, torque=0.5 * t_tab * (1 - 1e-9))).startswith("motor.torque")


def test_regen_torque_may_reverse_but_keeps_the_band(train_a200):
    """Fig. 13-15: 200 -> -200 N m on the 200 N m tables; regen-to-drive -200 -> 200."""
    drive_regen = _api(train_a200, torque=200.0, regen_torque=-200.0, t_star=0.05)
    assert float(drive_regen.motor.regen_torque) == -200.0
    _api(train_a200, torque=-200.0, regen_torque=200.0, t_star=0.05)
    assert _error(lambda: _api(train_a200, torque=200.0, regen_torque=-1000.0, t_star=0.05)
                  ).startswith("motor.regen_torque = -1000.0 N m: outside")
    assert _error(lambda: _api(train_a200, torque=-200.0, regen_torque=-200.0, t_star=0.05)
                  ).startswith("motor.torque = -200.0 N m: it loads")
    # without a reversal (t_star = inf) the regen torque is never used
    _api(train_a200, torque=200.0, regen_torque=-1000.0)


def test_figure_cases_pass():
    from jaxgear.cli.transient import FIG13, FIG15

    for case in (FIG13, FIG15):
        s = paper_train("A", case["torque"], damping="transient", ripple=case["ripple"])
        _api(s, regen_torque=case["regen_torque"], t_star=case["t_star"])
    for torque, ripple in ((70.0, 0.3), (200.0, 0.3), (200.0, 0.25)):
        validate(paper_train("A", torque, ripple=ripple))


def test_static_deflection_cap_on_an_untabulated_graph():
    """single-stage.toml has no mesh load: only the 100 um cap on Fbar/kbar = T/(r1 kbar)."""
    train = cfg.parse_config(example_toml("single-stage"))
    (mesh,) = train.meshes
    assert mesh.excitation.load is None
    r1, kbar = float(mesh.base_radius[0]), float(mesh.excitation.kbar)
    cap = 100e-6 * kbar * r1                  # N m
    set_value(train, "torque", 0.99 * cap)
    msg = _error(lambda: set_value(train, "torque", 1.01 * cap))
    assert msg.startswith(f"motor.torque = {1.01 * cap!r} N m") and "100 um" in msg
    assert _error(lambda: cfg.apply_overrides(train, ["torque=1e9"])).startswith(
        "motor.torque = 1000000000.0 N m")


def _closed_form_forces(train, t):
    """Torque balance: a chain of fixed-axis meshes (F1 = T/r1, F2 = F1 rb1/ra2, ...) or
    one planetary stage driven at the sun (every planet mesh T/(N r_s), equal planets)."""
    if train.meshes[0].carrier is not None:
        n = len(train.meshes) // 2
        return np.full(len(train.meshes), t / (n * float(train.meshes[0].base_radius[0])))
    out, torque = [], t
    for m in train.meshes:
        ra, rb = (float(x) for x in m.base_radius)
        out.append(torque / ra)
        torque = out[-1] * rb
    return np.array(out)


@pytest.mark.parametrize("example, rtol", [("planetary", 1e-9), ("three-stage", 1e-4),
                                           ("compliant-countershaft", 1e-9)])
def test_static_forces_of_the_check_match_the_torque_balance(example, rtol):
    """The check's static forces (numpy) and GearTrain.mean_mesh_forces (JAX) against the
    torque balance. three-stage.toml rounds its radii to um, so its tooth-count speed
    ratios and radii disagree by ~2e-5, which the static solution spreads over the meshes."""
    train = jg.model.graph.as_train(cfg.parse_config(example_toml(example)))
    t = float(train.motor.torque)
    want = _closed_form_forces(train, t)
    np.testing.assert_allclose(_unit_mesh_forces(train) * t, want, rtol=rtol)
    np.testing.assert_allclose(np.asarray(train.mean_mesh_forces()), want, rtol=rtol)


def test_validation_skips_tracers(train_a200):
    f = jax.jit(lambda t: validate(_motor_edit(train_a200, torque=t)).motor.torque)
    assert float(f(1e9)) == 1e9


# ---- speeds --------------------------------------------------------------------------------
@pytest.mark.parametrize("rpm, needle", [(0.0, "rpm = 0.0 rev/min: must be > 0"),
                                         (-100.0, "rpm = -100.0 rev/min: must be > 0"),
                                         (float("nan"), "rpm = nan rev/min: must be finite"),
                                         (2e5, "rpm = 200000.0 rev/min: must be <= 100000")])
def test_speed_refused(rpm, needle):
    assert needle in _error(lambda: check_speed("rpm", rpm))
    check_speed("rpm", MAX_SPEED_RPM)


def test_speed_grid_error_names_only_the_offending_speeds():
    from jaxgear.analysis.sweep import check_rpm_grid

    msg = _error(lambda: check_rpm_grid(np.linspace(0.0, 20000.0, 201)))
    assert msg == "rpm[0] = 0.0 rev/min (1 of 201 speeds): must be > 0"
    grid = np.linspace(1000.0, 20000.0, 201)
    grid[[5, 7, 9, 11, 13]] = np.nan
    msg = _error(lambda: check_rpm_grid(grid))
    assert msg.startswith("rpm[5] = nan rev/min, rpm[7] = nan rev/min, rpm[9] = nan rev/min and 2 more"
                          " (5 of 201 speeds)")


def test_speed_checked_where_the_analyses_take_it(train_a200):
    model = jg.make_model("nti", "exact")
    assert "must be <= 100000" in _error(lambda: jg.simulate(train_a200, model, 2e5, 0.01))
    assert "rpm = 0.0 rev/min" in _error(lambda: jg.simulate(train_a200, model, 0.0, 0.01))


def test_long_arrays_are_summarised():
    msg = _error(lambda: check_positive("x", np.arange(100.0) - 1.0, "m"))
    assert msg == "x[0] = -1.0 m, x[1] = 0.0 m (2 of 100 values): must be finite and positive"


# ---- [source] and the float text of config files -------------------------------------------
SOURCE = {"train": "A", "torque_nm": 200.0, "damping": "steady", "fd_hz": 45.0}


@pytest.mark.parametrize("key, value, needle", [
    ("train", "Z", "source.train = 'Z'"),
    ("torque_nm", 150.0, "source.torque_nm = 150.0 N m"),
    ("damping", "wet", "source.damping = 'wet'"),
    ("fd_hz", -1.0, "source.fd_hz = -1.0 Hz"),
    ("colour", "red", "unknown key source.colour"),
])
@pytest.mark.parametrize("form", ["graph", "paper"])
def test_bad_source_is_refused(train_a200, form, key, value, needle):
    source = {**SOURCE, key: value}
    text = (cfg.graph_to_toml(train_a200, source) if form == "graph"
            else cfg.to_toml(cfg.system_to_dict(train_a200, source)))
    assert needle in _error(lambda: cfg.parse_config(text))
    good = {**SOURCE}
    cfg.parse_config(cfg.graph_to_toml(train_a200, good) if form == "graph"
                     else cfg.to_toml(cfg.system_to_dict(train_a200, good)))


def test_source_written_by_jaxgear_config_reads_back(capsys):
    for argv in (["config"], ["config", "--format", "paper"], ["config", "--train", "B"]):
        code, text, _ = _cli(capsys, *argv)
        assert code == 0
        cfg.parse_config(text)


@pytest.mark.parametrize("form", ["graph", "paper"])
def test_floats_are_written_as_typed_and_read_back(capsys, train_a200, form):
    code, text, _ = _cli(capsys, "config", "--format", form)
    assert code == 0
    key = "half_backlash" if form == "graph" else "b1"
    assert re.search(rf"^{key} = 0\.000169\b", text, flags=re.M)
    # no float carries noise digits beyond 15 significant ones where 15 read back within 1 ulp
    for number in re.findall(r"(?<![\w.])-?\d+\.\d+(?:e[-+]?\d+)?", text):
        v = float(number)
        short = float(f"{v:.15g}")
        assert number == repr(v) and (short == v or abs(short - v) > math.ulp(v)), number
    back = cfg.parse_config(text)
    want = train_a200 if form == "paper" else paper_graph(train_a200)
    la, lb = jax.tree_util.tree_leaves(want), jax.tree_util.tree_leaves(back)
    assert len(la) == len(lb)
    for a, b in zip(la, lb):
        np.testing.assert_allclose(np.asarray(b), np.asarray(a), rtol=1e-12)


def test_a_transient_scenario_is_checked_before_any_work(monkeypatch):
    """run_transient checks every reversal of its scenario against the tables' torque band
    (docs/model.md, Validity ranges) before it integrates: 200 -> -1e9 N m on the 200 N m
    tables is refused naming motor.regen_torque; the paper's 200 -> -200 N m is not."""
    from jaxgear.analysis import transient as T

    def no_work(*a, **k):
        raise AssertionError("integrated before checking the scenario")

    monkeypatch.setattr(T, "steady_start", no_work)
    s = jg.paper_train(damping="transient")
    m = jg.make_model("3dof")
    with pytest.raises(ParameterError, match=r"motor\.regen_torque = -1000000000\.0 N m"):
        T.run_transient(s, m, 9000.0, T.reversal(200.0, -1e9, 0.05), 0.1)
    with pytest.raises(AssertionError, match="integrated"):     # valid: it goes on to work
        T.run_transient(s, m, 9000.0, T.reversal(200.0, -200.0, 0.05), 0.1)


# ---- unit slips: plausibility ranges (docs/model.md, Validity ranges) --------------------------
SLIPS = [  # (text in single-stage.toml, the slip, the start of the message, the hint)
    ("half_backlash = 0.169e-3", "half_backlash = 40", "mesh.m1.half_backlash = 40.0 m: above", "is the unit m?"),
    ("half_backlash = 0.169e-3", "half_backlash = 0.169", "mesh.m1.half_backlash = 0.169 m", "mm x 1e-3"),
    ("base_radius_m = [0.028775, 0.117979]", "base_radius_m = [28.775, 117.979]",
     "mesh.m1.base_radius_m[0] = 28.775 m, mesh.m1.base_radius_m[1] = 117.979 m", "is the unit m?"),
    ("kbar = 668e6", "kbar = 668", "mesh.m1.kbar = 668.0 N/m: outside [100000, 1e+13] N/m",
     "is the unit N/m?"),
    ("dbar = 10.41e-6", "dbar = 10.41", "mesh.m1.dbar = 10.41 m: above 0.0001 m", "is the unit m?"),
    ("upsilon = [0.0, 0.0, 0.0]", "upsilon = [5.0, 0.0, 0.0]", "mesh.m1.upsilon[0] = 5.0 m",
     "is the unit m?"),
]


@pytest.mark.parametrize("was, slip, start, hint", SLIPS, ids=[s[1].split(" =")[0] + ":" + s[1].split("= ")[1]
                                                              for s in SLIPS])
def test_unit_slips_in_a_file_are_refused(capsys, tmp_path, was, slip, start, hint):
    """A value typed in the wrong unit (um or mm as m, N/um as N/m) is refused, with the unit,
    the range and the question which unit was meant; one line, exit 2."""
    text = example_toml("single-stage")
    assert was in text
    f = tmp_path / "slip.toml"
    f.write_text(text.replace(was, slip, 1))
    code, out, err = _cli(capsys, "modes", "--config", str(f))
    assert (code, out) == (2, "") and len(err.splitlines()) == 1
    assert err.startswith(f"jaxgear modes: error: {start}") and hint in err


@pytest.mark.parametrize("argv, start", [
    (["--set", "b1=40"], "b1 = 40.0 m: above 0.005 m: a half backlash"),          # the paper's form
    (["--set", "mesh.m2.half_backlash=40"], "mesh.m2.half_backlash = 40.0 m: above 0.005 m"),
    (["--set", "k1=668"], "mesh1.kbar = 668.0 N/m: outside"),
    (["--set", "mesh.m1.base_radius_m.2=117.979"],
     "mesh.m1.base_radius_m[1] = 117.979 m (1 of 2 values): above 5 m"),
])
def test_unit_slips_by_set_are_refused(capsys, argv, start):
    code, out, err = _cli(capsys, "modes", *argv)
    assert (code, out) == (2, "") and len(err.splitlines()) == 1
    assert err.startswith(f"jaxgear modes: error: {start}") and "is the unit" in err


def test_plausibility_ranges_end_where_docs_say():
    """The bounds of docs/model.md, Validity ranges: half backlash <= 5 mm, base radius <= 5 m,
    kbar in [1e5, 1e13] N/m, dbar <= 100 um, |upsilon_k| <= 1 mm, inertia >= 1e-12 kg m^2,
    shaft stiffness <= 1e12 N m/rad; inside them a value passes."""
    g = paper_graph(paper_train("A", 200.0))
    set_value(g, "mesh.m1.half_backlash", 5e-3)
    assert _error(lambda: set_value(g, "mesh.m1.half_backlash", 5.001e-3)).startswith(
        "mesh.m1.half_backlash = 0.005001 m: above 0.005 m")
    single = cfg.parse_config(example_toml("single-stage"))
    set_value(single, "mesh.m1.dbar", 99e-6)
    assert "above 0.0001 m" in _error(lambda: set_value(single, "mesh.m1.dbar", 101e-6))
    exc = dict(kappa=[0.0], phi=[0.0], dbar=1e-5, delta=[0.0], psi=[0.0])
    jg.MeshExcitation(kbar=1e5, **exc)
    jg.MeshExcitation(kbar=1e13, **exc)
    for kbar in (0.99e5, 1.01e13):
        assert _error(lambda: jg.MeshExcitation(kbar=kbar, **exc)).startswith(f"mesh.kbar = {kbar!r} N/m: outside")
    set_value(g, "body.g1.inertia", 1e-12)
    assert _error(lambda: set_value(g, "I1", 0.99e-12)).startswith(
        "body.g1.inertia = 9.9e-13 kg m^2: below 1e-12 kg m^2")
    set_value(g, "kt", 1e12)
    assert _error(lambda: set_value(g, "kt", 1.01e12)).startswith(
        "shaft.driveline.stiffness = 1010000000000.0 N m/rad: above 1e+12 N m/rad")
    jg.MeshExcitation(kbar=1e8, upsilon=[1e-3], theta=[0.0], **exc)
    assert "mesh.upsilon = 0.0011 m" in _error(lambda: jg.MeshExcitation(kbar=1e8, upsilon=[1.1e-3],
                                                                         theta=[0.0], **exc))


def _mesh(teeth, radii):
    exc = jg.MeshExcitation(kbar=5e8, kappa=[0.0], phi=[0.0], dbar=1e-5, delta=[0.0], psi=[0.0])
    return jg.Mesh("m1", ("a", "b"), teeth, radii, 1e-4, exc)


def test_teeth_that_contradict_the_base_radii_are_refused(capsys, tmp_path):
    """Gears in mesh share the base pitch 2 pi r_b / Z: r_b2 / r_b1 = Z2 / Z1. Teeth [25, 37]
    with base radii 25 / 73 mm (ratio 2.92 against 1.48) are refused naming both; a 1 %
    difference (radii rounded in a file) passes."""
    msg = _error(lambda: _mesh((25, 37), [0.025, 0.073]))
    assert msg.startswith("mesh.m1: teeth = [25, 37] and base_radius_m = [0.025, 0.073] m disagree")
    assert "1.48" in msg and "2.92" in msg
    _mesh((25, 37), [0.025, 0.025 * 37 / 25 * 1.0099])
    assert _error(lambda: _mesh((25, 37), [0.025, 0.025 * 37 / 25 * 1.0101])).startswith("mesh.m1: teeth")
    # in a file (with its tooth table: the ratio is named, not the table's radii) and the paper's form
    text = example_toml("single-stage").replace("teeth = [20, 82]", "teeth = [25, 37]")
    (tmp_path / "t.toml").write_text(text)
    code, _, err = _cli(capsys, "modes", "--config", str(tmp_path / "t.toml"))
    assert code == 2 and err.startswith("jaxgear modes: error: mesh.m1: teeth = [25, 37] and base_radius_m")
    d = cfg.system_to_dict(paper_train("A", 200.0))
    d["gears"]["teeth"] = [20, 81, 33, 82]           # the prose's order (docs/model.md 1)
    assert _error(lambda: cfg.config_from_dict(d)).startswith("mesh 1: teeth Z1, Z2 = [20, 81] and radii r1, r2")


@pytest.mark.parametrize("teeth", ["[0, 82]", "[-20, 82]", "[20, 0]"])
def test_bad_teeth_with_a_tooth_table_are_bad_teeth(capsys, tmp_path, teeth):
    """Zero or negative teeth on a mesh with a [mesh.tooth] table: a bad tooth count, not a
    base-radius mismatch of the table."""
    text = example_toml("single-stage").replace("teeth = [20, 82]", f"teeth = {teeth}")
    assert "[mesh.tooth]" in text
    (tmp_path / "t.toml").write_text(text)
    code, _, err = _cli(capsys, "modes", "--config", str(tmp_path / "t.toml"))
    assert code == 2 and err == f"jaxgear modes: error: mesh.m1.teeth = {teeth}: need two positive tooth counts\n"
