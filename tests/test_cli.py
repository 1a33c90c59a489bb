"""The command line: JSON shapes, config round trip, errors that name the key."""

import csv
import io
import json
import tomllib

import numpy as np
import pytest

from jaxgear import ParameterError
from jaxgear.cli import main
from jaxgear.examples import example_toml
from jaxgear.speeds import parse_rpm, parse_span, parse_speed


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_modes_json(capsys):
    code, out, _ = run(capsys, "modes", "--train", "A", "--torque", "200", "--json")
    assert code == 0
    d = json.loads(out)
    assert {"frequencies_hz", "mode_shapes", "damping_ratios", "body_shapes", "bodies"} <= set(d)
    np.testing.assert_allclose(d["frequencies_hz"], [1474, 1930], rtol=0.01)
    assert all(s[0] == pytest.approx(1.0) for s in d["mode_shapes"])


#: The paper's driveline stiffness (N m/rad): printed "16.8 kN/rad resulting in fd = 45 Hz",
#: which with its inertias needs 168 kN m/rad (docs/model.md 7).
PAPER_KT = 168e3


def paper_3dof_hz(toml_text):
    """Natural frequencies (Hz) of the paper's 3-DOF model built by hand (docs/model.md 3) from
    a `jaxgear config` file read with tomllib: J = diag(I1, I23, I4), K = R^T diag(k1, k2, kt) R
    with R = [[r1, -r2, 0], [0, r3, -r4], [0, 0, 1]] (mesh deflections and the driveline twist)."""
    d = tomllib.loads(toml_text)
    inertia = np.array([b["inertia"] for b in d["body"]])
    (r1, r2), (r3, r4) = (m["base_radius_m"] for m in d["mesh"])
    k = np.array([d["mesh"][0]["kbar"], d["mesh"][1]["kbar"], d["shaft"][0]["stiffness"]])
    rows = np.array([[r1, -r2, 0.0], [0.0, r3, -r4], [0.0, 0.0, 1.0]])
    lam = np.linalg.eigvals(np.linalg.solve(np.diag(inertia), rows.T @ np.diag(k) @ rows))
    return np.sort(np.sqrt(lam.real)) / (2 * np.pi), k[2], (d["damping"]["alpha"], d["damping"]["beta"])


def test_modes_3dof_transient(capsys):
    """The general model's modes: the frequencies of the hand-built 3-DOF matrices, and with
    Rayleigh damping (c_j = beta kbar_j, ct = beta kt: C = alpha M + beta K) the damping
    ratios zeta = alpha / (2 w) + beta w / 2 of the transient set. kt is the input the preset
    solves for (fd = 45 Hz): the paper's value, its "16.8 kN/rad" read as 168 kN m/rad
    (docs/model.md 7; 170.0 here from the rounded inertias), within 1.5 %."""
    code, toml, _ = run(capsys, "config", "--damping", "transient")
    hz, kt, (alpha, beta) = paper_3dof_hz(toml)
    assert kt == pytest.approx(PAPER_KT, rel=0.015) and (alpha, beta) == (10.0, 28e-7)
    code, out, _ = run(capsys, "modes", "--model", "3dof", "--damping", "transient", "--json")
    d = json.loads(out)
    np.testing.assert_allclose(d["frequencies_hz"], hz, rtol=1e-9)
    w = 2 * np.pi * hz
    np.testing.assert_allclose(d["damping_ratios"], alpha / (2 * w) + beta * w / 2, rtol=1e-9)
    assert len(d["mode_shapes"]) == 3 and len(d["mode_shapes"][0]) == 3


def test_config_round_trip(capsys, tmp_path):
    code, toml, _ = run(capsys, "config", "--train", "A", "--torque", "70")
    assert code == 0
    f = tmp_path / "mine.toml"
    f.write_text(toml)
    _, a, _ = run(capsys, "modes", "--config", str(f), "--json")
    _, b, _ = run(capsys, "modes", "--train", "A", "--torque", "70", "--json")
    assert json.loads(a) == json.loads(b)


def test_set_overrides_change_the_answer(capsys):
    _, a, _ = run(capsys, "modes", "--json")
    _, b, _ = run(capsys, "modes", "--json", "--set", "I1=0.018", "--set", "k1=5e8")
    fa, fb = json.loads(a)["frequencies_hz"], json.loads(b)["frequencies_hz"]
    assert fb[0] < fa[0] and fb[1] < fa[1]


def test_set_fd_moves_the_driveline_mode(capsys):
    """--set fd=30 sets kt so that the hand-built 3-DOF model's lowest mode is at 30 Hz; the
    driveline mode is nearly the output inertia on kt, so kt scales as fd^2 from the paper's
    168 kN m/rad at 45 Hz (to the same 1.5 %)."""
    _, toml, _ = run(capsys, "config", "--set", "fd=30")
    hz, kt, _ = paper_3dof_hz(toml)
    assert hz[0] == pytest.approx(30.0, rel=1e-9)
    assert kt == pytest.approx(PAPER_KT * (30 / 45) ** 2, rel=0.015)
    _, out, _ = run(capsys, "modes", "--model", "3dof", "--json", "--set", "fd=30")
    np.testing.assert_allclose(json.loads(out)["frequencies_hz"], hz, rtol=1e-9)


def test_model_names_are_one_set_on_every_command(capsys):
    """modes and campbell take nti|ntv|3dof like sweep, orbits and sensitivity: nti and ntv
    are the drive-mode linearisation (2 modes of the paper's train), 3dof the general one
    (3 modes); an old name (2dof) is refused with one line saying which name to use."""
    _, nti, _ = run(capsys, "modes", "--model", "nti", "--json")
    _, ntv, _ = run(capsys, "modes", "--model", "ntv", "--json")
    _, train, _ = run(capsys, "modes", "--json")
    assert json.loads(nti) == json.loads(ntv) == json.loads(train)
    assert len(json.loads(nti)["frequencies_hz"]) == 2
    code, out, _ = run(capsys, "campbell", "--model", "3dof", "--json")
    assert code == 0 and len(json.loads(out)["frequencies_hz"]) == 3
    for argv in (["modes"], ["campbell"], ["sweep", "--rpm", "5000"], ["sensitivity"],
                 ["orbits", "--rpm", "6000:6100"]):
        code, out, err = run(capsys, *argv, "--model", "2dof")
        assert (code, out) == (2, "") and len(err.splitlines()) == 1, argv
        assert err.startswith(f"jaxgear {argv[0]}: error: --model 2dof:") and "use --model nti" in err
    code, _, err = run(capsys, "modes", "--model", "4dof")
    assert code == 2 and len(err.splitlines()) == 1 and "nti, ntv" in err and "3dof" in err


@pytest.mark.parametrize("edit, needle", [
    (("kappa =", "kapa ="), "mesh1.kapa"),
    (("I1 = 0.012", "I1 = -0.012"), "I1 = -0.012"),
    (("[driveline]", "[drivline]"), "[drivline]"),
    (("ze = 12.0", 'ze = "twelve"'), "motor.ze = 'twelve'"),
])
def test_config_errors_name_the_key(capsys, tmp_path, edit, needle):
    _, toml, _ = run(capsys, "config", "--format", "paper")
    f = tmp_path / "bad.toml"
    f.write_text(toml.replace(*edit, 1))
    code, out, err = run(capsys, "modes", "--config", str(f))
    assert code == 2 and out == ""
    assert needle in err


@pytest.mark.parametrize("argv, needle", [
    (["--set", "Ix=1"], "unknown parameter 'Ix'"),
    (["--set", "I1=abc"], "'abc' is not a number"),
    (["--set", "I1"], "NAME=VALUE"),
    (["--set", "kt=0"], "kt = 0.0"),
    (["--torque", "150"], "tabulates only"),
    (["--config", "/nonexistent.toml"], "/nonexistent.toml"),
])
def test_bad_options(capsys, argv, needle):
    code, out, err = run(capsys, "modes", *argv)
    assert code == 2 and needle in err


def test_config_and_train_conflict(capsys, tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("")
    code, _, err = run(capsys, "modes", "--config", str(f), "--train", "A")
    assert code == 2 and "--config" in err


def test_simulate_json_and_files(capsys, tmp_path):
    out_dir = tmp_path / "run"
    code, out, _ = run(capsys, "simulate", "--ripple", "0.1", "--ze", "12", "--rpm", "9000",
                       "--duration", "0.02", "--json", "--out", str(out_dir))
    assert code == 0
    d = json.loads(out)
    assert {"rms_um", "mean_force_n", "max_force_ratio", "separated_fraction"} <= set(d)
    assert d["separated_fraction"] == [0.0, 0.0]
    np.testing.assert_allclose(d["mean_force_n"], [6950.4, 18278.2], rtol=1e-3)
    assert sorted(p.name for p in out_dir.iterdir()) == ["simulate.csv", "simulate.png"]
    header = (out_dir / "simulate.csv").read_text().splitlines()[0]
    assert header.startswith("t_s,q1_m,q2_m")
    code, out, _ = run(capsys, "simulate", "--rpm", "9000", "--duration", "0.02")
    assert "nti model, exact backlash, train A, 200 N m" in out.splitlines()[0]


def test_failed_run_writes_nothing(capsys, tmp_path):
    out_dir = tmp_path / "never"
    code, _, err = run(capsys, "simulate", "--rpm", "-5", "--out", str(out_dir))
    assert code == 2 and "--rpm '-5': speeds must be > 0 rev/min" in err
    assert not out_dir.exists()


def test_sweep_json_and_files(capsys, tmp_path):
    out_dir = tmp_path / "sw"
    code, out, _ = run(capsys, "sweep", "--ripple", "0.1", "--ze", "12", "--rpm", "6000:8000:1000",
                       "--direction", "both", "--json", "--out", str(out_dir))
    assert code == 0
    d = json.loads(out)
    assert d["rpm"] == [6000.0, 7000.0, 8000.0]
    for lab in ("up", "down"):
        assert np.shape(d[lab]["rms_um"]) == (2, 3)
        assert d[lab]["motion"] == [["NI"] * 3, ["NI"] * 3]
    assert set(d["timing_s"]) == {"total", "compile"}
    np.testing.assert_allclose(d["up"]["rms_um"], d["down"]["rms_um"], rtol=1e-2)
    assert sorted(p.name for p in out_dir.iterdir()) == ["sweep.csv", "sweep.png"]
    header = (out_dir / "sweep.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["rpm", "up_rms_q1_um", "up_rms_q2_um"]
    rows = list(csv.DictReader(io.StringIO((out_dir / "sweep.csv").read_text())))
    for lab in ("up", "down"):      # the motion as the JSON and README name it
        for j in (1, 2):
            assert [r[f"{lab}_motion{j}"] for r in rows] == d[lab]["motion"][j - 1]


def test_sweep_text_names_train_backlash_and_excitation(capsys, tmp_path):
    """A graph train's sweep (single-stage.toml, its mesh named "pw"): the header names the
    file, the backlash and the file's excitation; the CSV names the mesh by its name, as
    the shafts are named by theirs (mesh_labels: q_NAME; the paper's m1, m2 keep q1, q2)."""
    from jaxgear.model.graph import mesh_labels

    f = tmp_path / "single.toml"
    f.write_text(example_toml("single-stage").replace('name = "m1"', 'name = "pw"'))
    out_dir = tmp_path / "sw"
    code, out, _ = run(capsys, "sweep", "--config", str(f), "--rpm", "7000", "--direction", "up",
                       "--backlash", "smooth", "--width", "0.5e-6", "--steps-per-cycle", "8",
                       "--measure-revs", "2", "--out", str(out_dir))
    assert code == 0
    head = out.splitlines()[0]
    assert "config single.toml" in head and "smooth backlash (width 0.5 um)" in head
    assert "excitation: the file's mesh series" in head and "peak q_pw rms" in out
    header = (out_dir / "sweep.csv").read_text().splitlines()[0].split(",")
    assert header == ["rpm", "up_rms_q_pw_um", "up_p2p_q_pw_um", "up_max_force_ratio_pw",
                      "up_separated_fraction_pw", "up_motion_pw", "up_force_rms_pw_n"]
    assert mesh_labels(("m1", "m2"), "rms_q") == ("rms_q1", "rms_q2")
    assert mesh_labels(("m2", "m1")) == ("q_m2", "q_m1")


def test_sweep_one_direction(capsys):
    code, out, _ = run(capsys, "sweep", "--rpm", "7000", "--direction", "down", "--json")
    d = json.loads(out)
    assert "down" in d and "up" not in d


@pytest.mark.parametrize("rpm, needle", [("5000:4000:100", "start <= stop"), ("", "rpm is empty")])
def test_sweep_bad_range(capsys, tmp_path, rpm, needle):
    out_dir = tmp_path / "no"
    code, _, err = run(capsys, "sweep", "--rpm", rpm, "--out", str(out_dir))
    assert code == 2 and needle in err and not out_dir.exists()


# ---- speeds: one parser (jaxgear.speeds) behind every --rpm ----------------------------------
def _span(text):
    return parse_span(text, "--rpm", ordered=True)


@pytest.mark.parametrize("argv, rpm, parse", [
    (["sweep", "--json"], "3000,2000,2500", parse_rpm),         # out of order
    (["sweep", "--json"], "2000,2500,2500", parse_rpm),         # a speed twice
    (["sweep", "--method", "linear", "--json"], "3000,2000,2500", parse_rpm),
    (["sensitivity", "--json"], "6000,5000", parse_rpm),
    (["campbell", "--json"], "3000:2000", _span),
    (["simulate", "--json"], "4000:5000", parse_speed),
    (["transient", "--json"], "4000:5000", parse_speed),
    (["orbits", "--json"], "0:7000", lambda t: parse_span(t, "--rpm")),
], ids=lambda v: v if isinstance(v, str) else None)
def test_every_rpm_goes_through_jaxgear_speeds(capsys, tmp_path, monkeypatch, argv, rpm, parse):
    """A bad --rpm is refused before any work with exactly the message of jaxgear.speeds: one
    line naming --rpm, exit 2, nothing on stdout, no --out folder. A list out of order is
    refused (its rows would be stored ascending against the speeds as given); one line of
    usage-free text for a range given where one speed is due (transient, simulate)."""
    import jaxgear.cli.common as common

    def no_work(*a, **k):
        raise AssertionError("the command started its work before checking --rpm")

    monkeypatch.setattr(common, "_build_tables_system", no_work)
    with pytest.raises(ParameterError) as want:
        parse(rpm)
    out_dir = tmp_path / "out"
    code, out, err = run(capsys, *argv, "--rpm", rpm, "--out", str(out_dir))
    assert (code, out) == (2, "")
    assert err == f"jaxgear {argv[0]}: error: {want.value}\n"
    assert err.startswith(f"jaxgear {argv[0]}: error: --rpm {rpm!r}") and not out_dir.exists()


# ---- a file's own values are the default ------------------------------------------------------
class _Stop(Exception):
    """Raised by a stand-in for the transient's integration, carrying what it was given."""


def _transient_system(capsys, monkeypatch, *argv):
    """The drivetrain `jaxgear transient ARGV` integrates (the integration stubbed out)."""
    import jaxgear.analysis.transient as T

    def stop(system, *a, **k):
        raise _Stop(system)

    monkeypatch.setattr(T, "run_transient", stop)
    with pytest.raises(_Stop) as got:
        main(["transient", "--rpm", "9000", *argv])
    capsys.readouterr()
    return got.value.args[0]


def test_transient_keeps_the_files_damping(capsys, monkeypatch, tmp_path):
    """transient --config F uses F's [damping]; --damping names a preset only when given; the
    paper's tables take the paper's transient set (Sec. 4) by default."""
    _, text, _ = run(capsys, "config")
    f = tmp_path / "own.toml"
    f.write_text(text.replace("alpha = 479.0", "alpha = 123.0").replace("beta = 1.4e-07", "beta = 4.5e-07"))
    ab = lambda s: (float(s.alpha), float(s.beta))  # noqa: E731
    assert ab(_transient_system(capsys, monkeypatch, "--config", str(f))) == (123.0, 4.5e-7)
    assert ab(_transient_system(capsys, monkeypatch, "--config", str(f), "--damping", "steady")) == (479.0, 1.4e-7)
    assert ab(_transient_system(capsys, monkeypatch, "--config", str(f), "--damping", "transient")) == (10.0, 28e-7)
    assert ab(_transient_system(capsys, monkeypatch)) == (10.0, 28e-7)
    assert ab(_transient_system(capsys, monkeypatch, "--damping", "steady")) == (479.0, 1.4e-7)


def test_a_files_excitation_is_said_and_used(capsys, tmp_path):
    """For a config file the header says the file's mesh series give the excitation (not the
    paper's tables), its ripple is the default of --ripple (file ripple 0.2 = the paper's
    train with --ripple 0.2), and the help says the default is the train's."""
    _, text, _ = run(capsys, "config")
    f = tmp_path / "rippled.toml"
    f.write_text(text.replace("ripple = [0.0]", "ripple = [0.2]", 1))
    code, out, _ = run(capsys, "sweep", "--method", "linear", "--config", str(f), "--rpm", "5000:7000:1000")
    head = out.splitlines()[0]
    assert code == 0 and "config rippled.toml" in head and "excitation: the file's mesh series" in head
    assert "paper's tables" not in out
    _, a, _ = run(capsys, "sweep", "--method", "linear", "--config", str(f), "--rpm", "5000:7000:1000", "--json")
    _, b, _ = run(capsys, "sweep", "--method", "linear", "--ripple", "0.2", "--rpm", "5000:7000:1000", "--json")
    np.testing.assert_allclose(json.loads(a)["rms_um"], json.loads(b)["rms_um"], rtol=1e-12)
    assert np.max(json.loads(a)["rms_um"]) > 0
    from jaxgear.cli.app import _parser

    for command in ("sweep", "simulate", "transient", "sensitivity", "orbits"):
        sub = _parser()._subparsers._group_actions[0].choices[command]
        text = " ".join(sub.format_help().split())
        assert "(default: the train's; 0 for the paper's train)" in text, command
        assert "(default: the train's; 12 for the paper's train)" in text, command
        assert "dimensionless (default 0)" not in text and "revolution (default 12)" not in text


@pytest.mark.parametrize("text, what", [("", "is empty"), ("# nothing here\n\n", "is empty"),
                                        ('name = "x"\n[source]\nnote = "y"\n', "holds only name, source")])
def test_an_empty_file_says_so(capsys, tmp_path, text, what):
    """A file without drivetrain tables: said so, with what it needs (not "missing table
    [inertia]")."""
    f = tmp_path / "empty.toml"
    f.write_text(text)
    code, out, err = run(capsys, "modes", "--config", str(f))
    assert (code, out) == (2, "") and len(err.splitlines()) == 1
    assert err.startswith(f"jaxgear modes: error: config file {str(f)!r} {what}: no drivetrain;")
    assert "[[body]]" in err and "[inertia]" in err and "jaxgear config --example" in err
