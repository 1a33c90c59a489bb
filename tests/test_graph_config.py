"""Gear-train graphs in TOML, dotted parameter names, the worked examples."""

import json
import math
import re
import tomllib

import jax
import numpy as np
import pytest

import jaxgear as jg
from jaxgear import config as cfg
from jaxgear.cli import main
from jaxgear.examples import example_names, example_toml, example_train
from jaxgear.model.graph import GearTrain, paper_graph
from jaxgear.model.paths import get_value, parameter_names, resolve_name, set_value, short_names

def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def leaves_close(a, b, rtol=1e-14):
    la, lb = jax.tree_util.tree_leaves(a), jax.tree_util.tree_leaves(b)
    assert len(la) == len(lb)
    for x, y in zip(la, lb):
        np.testing.assert_allclose(np.asarray(x, float), np.asarray(y, float), rtol=rtol, atol=0.0)


def same_modes(a, b, dof, rtol=1e-9):
    ma, mb = jg.modes(a, dof), jg.modes(b, dof)
    np.testing.assert_allclose(ma.frequencies_hz, mb.frequencies_hz, rtol=rtol)
    np.testing.assert_allclose(ma.damping_ratios, mb.damping_ratios, rtol=rtol)
    np.testing.assert_allclose(ma.shapes, mb.shapes, rtol=rtol, atol=1e-9)


# ---- the paper's train in graph form ---------------------------------------------------
@pytest.fixture(scope="module")
def paper_text():
    return cfg.paper_graph_toml("A", 200.0)


def _rows_hz(inertia, rows, k):
    """Natural frequencies (Hz) of J phi'' + R^T diag(k) R phi = 0 (numpy)."""
    lam = np.linalg.eigvals(np.linalg.solve(np.diag(inertia), rows.T @ np.diag(k) @ rows))
    return np.sort(np.sqrt(lam.real)) / (2 * np.pi)


def paper_graph_by_hand():
    """The paper's train A at 200 N m as a graph, typed from the paper (docs/model.md 1, 7):
    Table 1 (teeth 20/82/33/81, transverse modules 3.175/3.0 mm, 25 deg; total backlash
    0.338/0.240 mm), Sec. 2.2 (inertias, steady damping), Table 2 (train A, 200 N m, eps = 0),
    the mesh loads of the torque balance (T/r1, T r2/(r1 r3)), and kt solved here, by
    bisection on the 3-DOF matrices written out by hand, for a driveline mode at 45 Hz."""
    z = (20, 82, 33, 81)
    mt = (3.175e-3, 3.175e-3, 3.0e-3, 3.0e-3)
    r = [m * n * math.cos(math.radians(25.0)) / 2 for m, n in zip(mt, z)]
    inertia = (0.012, 0.129, 0.1)
    um, n_um = 1e-6, 1e6
    loads = (200.0 / r[0], 200.0 * r[1] / (r[0] * r[2]))
    m1 = jg.MeshExcitation(668 * n_um, np.array([12.89, 1.19, 2.84]) * n_um, [0.24, -0.14, 0.77],
                           10.41 * um, np.array([0.20, 0.02, 0.04]) * um, [-2.90, 3.04, -2.37],
                           [0.0] * 3, [0.0] * 3, load=loads[0])
    m2 = jg.MeshExcitation(831 * n_um, np.array([11.43, 4.74, 1.79]) * n_um, [-1.55, -1.33, -0.91],
                           21.98 * um, np.array([0.30, 0.13, 0.05]) * um, [1.59, 1.81, 2.22],
                           [0.0] * 3, [0.0] * 3, load=loads[1])
    rows = np.array([[r[0], -r[1], 0.0], [0.0, r[2], -r[3]], [0.0, 0.0, 1.0]])
    lo, hi = 1e3, 1e7
    for _ in range(200):                         # the driveline mode grows with kt
        kt = math.sqrt(lo * hi)
        lo, hi = (kt, hi) if _rows_hz(inertia, rows, [668e6, 831e6, kt])[0] < 45.0 else (lo, kt)
    bodies = [jg.Body("g1", inertia[0]), jg.Body("g23", inertia[1]), jg.Body("g4", inertia[2])]
    meshes = [jg.Mesh("m1", ("g1", "g23"), z[:2], np.array(r[:2]), 0.338e-3 / 2, m1),
              jg.Mesh("m2", ("g23", "g4"), z[2:], np.array(r[2:]), 0.240e-3 / 2, m2)]
    shafts = [jg.Shaft("driveline", ("g4", "ground"), kt)]
    return jg.GearTrain(bodies, meshes, shafts, jg.Motor(200.0), "g1", "g4", alpha=479.0, beta=1.4e-7)


def test_paper_graph_against_the_paper_typed_by_hand(paper_text):
    """paper_graph of the preset and the graph file `jaxgear config` writes against the train
    built by hand from the paper's tables: every leaf (inertias, radii, backlash, the Table 2
    series, loads, kt, damping, motor), the names, the structure (speed ratios, mesh orders)
    and the modes. kt: the paper's "16.8 kN/rad" read as 168 kN m/rad (docs/model.md 7)."""
    hand = paper_graph_by_hand()
    kt = float(hand.shafts[0].stiffness)
    assert kt == pytest.approx(168e3, rel=0.015)
    assert hand.speed_ratio("g4") == pytest.approx((20 / 82) * (33 / 81), rel=1e-12)
    for other in (paper_graph(jg.paper_train("A", 200.0)), cfg.parse_config(paper_text)):
        assert (other.body_names, other.mesh_names, other.shaft_names) == (
            hand.body_names, hand.mesh_names, hand.shaft_names)
        assert [m.bodies for m in other.meshes] == [m.bodies for m in hand.meshes]
        assert [m.teeth for m in other.meshes] == [m.teeth for m in hand.meshes]
        assert (other.motor_body, other.load_body, other.structure) == ("g1", "g4", hand.structure)
        leaves_close(other, hand, rtol=1e-9)        # kt: two solvers of the same 45 Hz
        for dof in (2, 3):
            same_modes(other, hand, dof, rtol=1e-8)


def test_cli_config_writes_the_graph_form(capsys, paper_text):
    code, out, _ = run(capsys, "config", "--train", "A", "--torque", "200")
    assert code == 0 and "[[body]]" in out and "[[mesh]]" in out and "[inertia]" not in out
    assert out == paper_text


@pytest.mark.parametrize("dof", [2, 3])
def test_paper_graph_file_gives_the_paper_modes(paper_text, dof):
    train = cfg.parse_config(paper_text)
    assert isinstance(train, GearTrain)
    assert train.body_names == ("g1", "g23", "g4") and train.mesh_names == ("m1", "m2")
    same_modes(train, jg.paper_train("A", 200.0), dof)


def test_two_stage_example_is_the_paper_train(paper_text):
    text = example_toml("two-stage")
    assert text.endswith(paper_text)          # comments on top of what the writer gives
    for dof in (2, 3):
        same_modes(example_train("two-stage"), jg.paper_train("A", 200.0), dof)


def test_floats_lose_their_noise_only():
    assert cfg._float_text(0.338e-3 / 2) == "0.000169"
    assert cfg._float_text(0.1 + 0.2) == "0.3"
    assert cfg._float_text(0.028775272238413637) == "0.028775272238413637"
    assert cfg._float_text(float("inf")) == "inf"
    assert "half_backlash = 0.000169 " in cfg.paper_graph_toml("A", 200.0)


def test_paper_form_still_reads_and_writes(capsys, tmp_path):
    code, out, _ = run(capsys, "config", "--format", "paper")
    assert code == 0 and "[inertia]" in out
    f = tmp_path / "paper.toml"
    f.write_text(out)
    assert isinstance(cfg.read_config(f), jg.Drivetrain)


# ---- examples --------------------------------------------------------------------------
#: the examples in graph form (the coupled ones, with [[rotor]] tables: tests/test_coupled.py)
GRAPH_EXAMPLES = [n for n in example_names() if "[[rotor]]" not in example_toml(n)]


@pytest.mark.parametrize("name", GRAPH_EXAMPLES)
def test_example_builds_runs_modes_and_round_trips(name):
    train = example_train(name)
    m = jg.modes(train)
    assert np.all(np.isfinite(m.frequencies_hz)) and np.all(np.asarray(m.frequencies_hz) > 0)
    if train.has_ground_shaft():
        assert np.all(np.isfinite(jg.modes(train, 3).frequencies_hz))
    back = cfg.parse_config(cfg.graph_to_toml(train))
    assert (back.body_names, back.mesh_names, back.shaft_names) == (
        train.body_names, train.mesh_names, train.shaft_names)
    assert (back.motor_body, back.load_body, back.structure) == (
        train.motor_body, train.load_body, train.structure)
    leaves_close(train, back)
    again = cfg.graph_to_toml(back)
    assert again == cfg.graph_to_toml(train)


@pytest.mark.parametrize("name", example_names())
def test_cli_writes_each_example(capsys, name):
    code, out, _ = run(capsys, "config", "--example", name)
    assert code == 0 and out == example_toml(name)


def test_three_stage_dbar_is_the_mesh_load():
    train = example_train("three-stage")
    assert train.mesh_names == ("m1", "m2", "m3") and len(train.bodies) == 4
    np.testing.assert_allclose(train.kbar * train.dbar, train.mean_mesh_forces(), rtol=1e-4)
    assert train.speed_ratio("output") == pytest.approx((23 / 61) * (19 / 67) * (21 / 59))


def test_compliant_countershaft_adds_one_mode():
    train = example_train("compliant-countershaft")
    assert train.body_names == ("g1", "g2", "g3", "g4")
    assert len(jg.modes(train).frequencies_hz) == 3
    assert get_value(train, "kt") == get_value(train, "shaft.driveline.stiffness")
    with pytest.raises(jg.ParameterError, match="I23.*body.g23.inertia"):
        set_value(train, "I23", 0.1)


def test_planetary_example_expands_the_stage():
    train = example_train("planetary")
    planets = [b for b in train.body_names if b.startswith("stage.p")]
    assert len(planets) == 3
    assert len(train.meshes) == 6 and all(m.carrier == "carrier" for m in train.meshes)
    assert sum(m.internal for m in train.meshes) == 3
    np.testing.assert_allclose(train.kbar * train.dbar, train.mean_mesh_forces(), rtol=2e-3)
    assert train.speed_ratio("carrier") == pytest.approx(24 / (24 + 66))


def test_planetary_sub_table_unknown_key():
    text = example_toml("planetary").replace("[planetary.ring_mesh]\nkbar", "[planetary.ring_mesh]\nkbr")
    with pytest.raises(jg.ParameterError, match=r"planetary\.stage\.ring_mesh\.kbr"):
        cfg.parse_config(text)


PLANET_MESHES = """
name = "one planet"
[motor]
body = "sun"
torque = 50.0
[load]
body = "carrier"
[damping]
alpha = 100.0
beta = 1e-7
[[body]]
name = "sun"
inertia = 0.01
[[body]]
name = "carrier"
inertia = 0.05
[[body]]
name = "planet"
inertia = 6e-5
mass = 0.3
[[mesh]]
name = "sp"
bodies = ["sun", "planet"]
teeth = [24, 21]
base_radius_m = [0.022552622898861802, 0.01973354503650408]
half_backlash = 5e-5
kbar = 4e8
dbar = 5.5e-6
carrier = "carrier"
carrier_radius_m = 0.045
pressure_angle_rad = 0.3490658503988659
internal = false
[[mesh]]
name = "rp"
bodies = ["ground", "planet"]
teeth = [66, 21]
base_radius_m = [0.06201971297186996, 0.01973354503650408]
half_backlash = 6e-5
kbar = 5e8
dbar = 4.4e-6
carrier = "carrier"
carrier_radius_m = 0.045
pressure_angle_rad = 0.3490658503988659
internal = true
phase = 0.25
"""


def test_explicit_planet_meshes_read_and_round_trip():
    train = cfg.parse_config(PLANET_MESHES)
    assert train.meshes[1].internal and train.meshes[1].bodies[0] == "ground"
    assert train.meshes[0].excitation.kappa.shape == (0,)      # no harmonics given
    assert np.all(np.isfinite(jg.modes(train).frequencies_hz))
    assert train.speed_ratio("carrier") == pytest.approx(24 / 90)
    leaves_close(train, cfg.parse_config(cfg.graph_to_toml(train)))
    with pytest.raises(jg.ParameterError, match=r"mesh\.sp.*carrier_radius_m"):
        cfg.parse_config(PLANET_MESHES.replace("carrier_radius_m = 0.045", "carrier_radius_m = 0.05", 1))


# ---- errors in files -------------------------------------------------------------------
@pytest.mark.parametrize("edit, needle", [
    (("kappa = [12.89e6", "kapa = [12.89e6"), ["mesh.m1.kapa", "[[mesh]] 'm1'", "kappa"]),
    (("inertia = 0.15", "inertia = 0.15\ninertai = 1.0"), ["body.wheel.inertai", "[[body]] 'wheel'"]),
    (("[load]\nbody", "[load]\nbdy"), ["load.bdy", "[load]"]),
    (("stiffness = 170e3", "stiffness = 170e3\nstifness = 1.0"), ["shaft.driveline.stifness"]),
    (("[[shaft]]", "[[shafts]]"), ["'shafts'"]),
    (("ze = 12.0", 'ze = "twelve"'), ["motor.ze = 'twelve'"]),
    (("inertia = 0.012", "inertia = -0.012"), ["body.pinion.inertia = -0.012"]),
    (("teeth = [20, 82]", "teeth = [20.0, 82]"), ["mesh.m1.teeth"]),
    (('[load]\nbody = "wheel"', '[load]\nbody = "whee"'), ["load.body = 'whee'"]),
    (("kbar = 668e6", "kbar = -668e6"), ["mesh.m1.kbar = -668000000.0"]),
])
def test_graph_file_errors_name_the_key(capsys, tmp_path, edit, needle):
    text = example_toml("single-stage")
    assert edit[0] in text
    f = tmp_path / "bad.toml"
    f.write_text(text.replace(*edit, 1))
    code, out, err = run(capsys, "modes", "--config", str(f))
    assert code == 2 and out == ""
    for n in needle:
        assert n in err


def test_missing_keys_are_named():
    text = example_toml("single-stage")
    with pytest.raises(jg.ParameterError, match=r"missing key mesh\.m1\.kbar"):
        cfg.parse_config(re.sub(r"(?m)^kbar = .*$", "", text))
    with pytest.raises(jg.ParameterError, match=r"missing table \[damping\]"):
        cfg.parse_config(text.replace("[damping]\nalpha = 479.0", "[source]\nnote = 'x'\n[x]\n").replace(
            "[x]\n", "").replace("beta = 1.4e-7", ""))


# ---- dotted names ----------------------------------------------------------------------
def test_parameter_names_cover_the_scheme():
    train = example_train("three-stage")
    names = parameter_names(train)
    for n in ("body.input.inertia", "body.output.mass", "shaft.driveline.stiffness",
              "shaft.driveline.damping", "mesh.m2.kbar", "mesh.m2.dbar", "mesh.m2.half_backlash",
              "mesh.m3.kappa.1", "mesh.m3.kappa.2", "mesh.m1.psi.2", "mesh.m1.phase",
              "mesh.m1.base_radius_m.2", "motor.torque", "motor.ripple", "motor.ripple.1",
              "motor.ripple_phase", "motor.ze", "motor.regen_torque", "motor.t_star", "motor.ramp",
              "damping.alpha", "damping.beta"):
        assert n in names, n
    assert "mesh.m3.kappa.3" not in names
    assert names["body.input.inertia"][0] == "kg m^2"
    assert get_value(train, "mesh.m3.kappa.2") == pytest.approx(3.5e6)
    assert get_value(train, "shaft.driveline.damping") == pytest.approx(1.2e-7 * 2.0e4)


def test_paper_short_names_on_the_paper_graph():
    train = paper_graph(jg.paper_train("A", 200.0))
    want = {"I1": "body.g1.inertia", "I23": "body.g23.inertia", "I4": "body.g4.inertia",
            "b1": "mesh.m1.half_backlash", "b2": "mesh.m2.half_backlash", "k1": "mesh.m1.kbar",
            "k2": "mesh.m2.kbar", "d1": "mesh.m1.dbar", "d2": "mesh.m2.dbar",
            "kt": "shaft.driveline.stiffness", "ze": "motor.ze", "ripple": "motor.ripple.1",
            "ripple_phase": "motor.ripple_phase.1", "torque": "motor.torque",
            "regen_torque": "motor.regen_torque", "t_star": "motor.t_star", "ramp": "motor.ramp",
            "alpha": "damping.alpha", "beta": "damping.beta"}
    assert short_names(train) == want
    for s, d in want.items():
        assert resolve_name(train, s) == d
    a = set_value(train, "I1", 0.015)
    b = set_value(train, "body.g1.inertia", 0.015)
    leaves_close(a, b, rtol=0)
    # the same change through the paper's Drivetrain and its short name
    same_modes(a, cfg.apply_overrides(jg.paper_train("A", 200.0), ["I1=0.015"]), 2)


@pytest.mark.parametrize("name, value, needle", [
    ("body.g1.inertia", -1.0, "body.g1.inertia = -1.0 kg m^2: must be finite and positive"),
    ("I23", 0.0, "body.g23.inertia = 0.0"),
    ("mesh.m1.kbar", float("nan"), "mesh.m1.kbar = nan"),
    ("mesh.m1.kappa.1", 7e8, "may not add up to kbar"),
    ("mesh.m2.half_backlash", -1e-4, "mesh.m2.half_backlash = -0.0001"),
    ("shaft.driveline.damping", -1.0, "shaft.driveline.damping = -1.0"),
    ("motor.ze", 0.0, "motor.ze = 0.0"),
    ("motor.torque", 0.0, "non-zero mean load"),
    ("damping.beta", -1.0, "damping.beta = -1.0"),
    ("body.g1.inertai", 1.0, "did you mean body.g1.inertia"),
    ("mesh.m1.kappa.9", 1.0, "mesh.m1.kappa"),
])
def test_set_value_refuses_bad_values(name, value, needle):
    train = paper_graph(jg.paper_train("A", 200.0))
    with pytest.raises(jg.ParameterError) as err:
        set_value(train, name, value)
    assert needle in str(err.value)


def test_set_value_accepts_tracers_and_differentiates():
    train = paper_graph(jg.paper_train("A", 200.0))

    def f1(inertia):
        return jg.modes(set_value(train, "body.g1.inertia", inertia)).frequencies_hz[0]

    i0, h = 0.012, 1e-6
    grad = float(jax.grad(f1)(i0))
    fd = (float(f1(i0 + h)) - float(f1(i0 - h))) / (2 * h)
    assert grad < 0
    assert grad == pytest.approx(fd, rel=1e-6)
    # a harmonic entry and a None leaf (shaft damping) under jit
    g = jax.jit(lambda k, c: set_value(set_value(train, "mesh.m1.kappa.2", k),
                                       "shaft.driveline.damping", c))(2e6, 30.0)
    assert float(g.meshes[0].excitation.kappa[1]) == 2e6 and float(g.shafts[0].damping) == 30.0


# ---- --set on the command line -----------------------------------------------------------
@pytest.fixture()
def three_stage_file(tmp_path):
    f = tmp_path / "three.toml"
    f.write_text(example_toml("three-stage"))
    return str(f)


def test_dotted_set_changes_the_answer(capsys, three_stage_file):
    _, a, _ = run(capsys, "modes", "--config", three_stage_file, "--json")
    code, b, _ = run(capsys, "modes", "--config", three_stage_file, "--json",
                     "--set", "mesh.m3.kbar=5e8", "--set", "body.output.inertia=0.3")
    assert code == 0
    fa, fb = json.loads(a)["frequencies_hz"], json.loads(b)["frequencies_hz"]
    assert fb[0] < fa[0]
    want = jg.modes(set_value(set_value(example_train("three-stage"), "mesh.m3.kbar", 5e8),
                              "body.output.inertia", 0.3))
    np.testing.assert_allclose(fb, want.frequencies_hz, rtol=1e-12)


@pytest.mark.parametrize("argv, needle", [
    (["--set", "body.input.inertia=-1"], "body.input.inertia = -1.0 kg m^2"),
    (["--set", "mesh.m9.kbar=1e8"], "unknown parameter 'mesh.m9.kbar'"),
    (["--set", "I1=0.1"], "body.g1.inertia, which this train lacks"),
    (["--set", "mesh.m1.kbar=abc"], "'abc' is not a number"),
    (["--set", "mesh.m1.dbar=0"], "mesh.m1.dbar = 0.0"),
])
def test_dotted_set_refuses_bad_values(capsys, three_stage_file, argv, needle):
    code, out, err = run(capsys, "modes", "--config", three_stage_file, *argv)
    assert code == 2 and out == "" and needle in err


def test_dotted_set_on_the_built_in_paper_train(capsys):
    code, _, err = run(capsys, "modes", "--set", "body.g1.inertia=-1")
    assert code == 2 and "body.g1.inertia = -1.0 kg m^2" in err
    _, a, _ = run(capsys, "modes", "--json", "--set", "body.g1.inertia=0.015")
    _, b, _ = run(capsys, "modes", "--json", "--set", "I1=0.015")
    assert json.loads(a)["frequencies_hz"] == json.loads(b)["frequencies_hz"]
    # a dotted name with no short name turns the Drivetrain into its graph
    out = cfg.apply_overrides(jg.paper_train("A", 200.0), ["mesh.m1.kappa.1=1e7", "I1=0.015"])
    assert isinstance(out, GearTrain) and float(out.meshes[0].excitation.kappa[0]) == 1e7
    assert float(out.bodies[0].inertia) == 0.015


def test_fd_and_damping_on_a_graph(capsys, tmp_path, paper_text):
    """--set fd=30 on a graph file: the shaft to ground gets the kt that the paper's Drivetrain
    gets (two routes: the graph's ground shaft, the Drivetrain's kt), the hand-built 3-DOF
    matrices of the written file have their lowest mode at 30 Hz, and kt scales as fd^2 from
    the paper's 168 kN m/rad at 45 Hz. The file's own [damping] is the default (a file with
    alpha = 100: zeta = alpha / (2 w) + beta w / 2 with its alpha); --damping names a preset."""
    f = tmp_path / "paper.toml"
    f.write_text(paper_text.replace("alpha = 479.0", "alpha = 100.0"))
    _, graph, _ = run(capsys, "config", "--config", str(f), "--set", "fd=30")
    _, paper, _ = run(capsys, "config", "--set", "fd=30")
    d = tomllib.loads(graph)
    kt = d["shaft"][0]["stiffness"]
    assert kt == pytest.approx(tomllib.loads(paper)["shaft"][0]["stiffness"], rel=1e-9)
    assert kt == pytest.approx(168e3 * (30 / 45) ** 2, rel=0.015)
    inertia = [b["inertia"] for b in d["body"]]
    (r1, r2), (r3, r4) = (m["base_radius_m"] for m in d["mesh"])
    rows = np.array([[r1, -r2, 0.0], [0.0, r3, -r4], [0.0, 0.0, 1.0]])
    hz = _rows_hz(inertia, rows, [d["mesh"][0]["kbar"], d["mesh"][1]["kbar"], kt])
    assert hz[0] == pytest.approx(30.0, rel=1e-9)
    _, out, _ = run(capsys, "modes", "--config", str(f), "--model", "3dof", "--json", "--set", "fd=30")
    np.testing.assert_allclose(json.loads(out)["frequencies_hz"], hz, rtol=1e-9)
    # the file's damping unless --damping is given
    _, own, _ = run(capsys, "modes", "--config", str(f), "--model", "3dof", "--json")
    m = json.loads(own)
    w = 2 * np.pi * np.asarray(m["frequencies_hz"])
    np.testing.assert_allclose(m["damping_ratios"], 100.0 / (2 * w) + 1.4e-7 * w / 2, rtol=1e-9)
    _, a, _ = run(capsys, "modes", "--config", str(f), "--json", "--damping", "transient")
    _, b, _ = run(capsys, "modes", "--json", "--damping", "transient")
    np.testing.assert_allclose(json.loads(a)["damping_ratios"], json.loads(b)["damping_ratios"], rtol=1e-12)


def test_names_lists_dotted_names_of_a_graph(capsys, three_stage_file):
    code, out, _ = run(capsys, "config", "--names", "--config", three_stage_file)
    assert code == 0 and "mesh.m3.kappa.1" in out and "body.shaft2.inertia" in out
    code, out, _ = run(capsys, "config", "--names")
    assert code == 0 and "I23" in out and "body.g23.inertia" in out


def test_example_with_set_writes_the_changed_graph(capsys):
    code, out, _ = run(capsys, "config", "--example", "single-stage", "--set", "body.wheel.inertia=0.2")
    assert code == 0
    train = cfg.parse_config(out)
    assert float(train.bodies[1].inertia) == 0.2
    code, _, err = run(capsys, "config", "--example", "single-stage", "--train", "A")
    assert code == 2 and "--example" in err


def test_graph_as_paper_inverts_paper_graph():
    system = jg.paper_train("B", 200.0)
    back = cfg.graph_as_paper(cfg.parse_config(cfg.graph_to_toml(system)))
    assert isinstance(back, jg.Drivetrain) and back.teeth == system.teeth
    leaves_close(system, back)
    assert cfg.graph_as_paper(example_train("compliant-countershaft")) is None
    assert cfg.graph_as_paper(example_train("three-stage")) is None
