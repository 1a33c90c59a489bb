"""The command line: JSON shapes, config round trip, errors that name the key."""

import csv
import io
import json

import numpy as np
import pytest

from jaxgear.cli import main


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


def test_modes_3dof_transient(capsys):
    code, out, _ = run(capsys, "modes", "--model", "3dof", "--damping", "transient", "--json")
    d = json.loads(out)
    assert d["frequencies_hz"][0] == pytest.approx(45.0)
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
    _, out, _ = run(capsys, "modes", "--model", "3dof", "--json", "--set", "fd=30")
    assert json.loads(out)["frequencies_hz"][0] == pytest.approx(30.0)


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
    assert code == 2 and "rpm = -5.0" in err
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


def test_sweep_text_names_train_backlash_and_excitation(capsys):
    code, out, _ = run(capsys, "sweep", "--rpm", "7000", "--direction", "up", "--backlash", "smooth",
                       "--width", "0.5e-6", "--steps-per-cycle", "8", "--measure-revs", "2")
    assert code == 0
    head = out.splitlines()[0]
    assert "train A, 200 N m" in head and "smooth backlash (width 0.5 um)" in head
    assert "the paper's tables" in head


def test_sweep_one_direction(capsys):
    code, out, _ = run(capsys, "sweep", "--rpm", "7000", "--direction", "down", "--json")
    d = json.loads(out)
    assert "down" in d and "up" not in d


@pytest.mark.parametrize("rpm, needle", [("5000:4000:100", "start <= stop"), ("", "rpm is empty")])
def test_sweep_bad_range(capsys, tmp_path, rpm, needle):
    out_dir = tmp_path / "no"
    code, _, err = run(capsys, "sweep", "--rpm", rpm, "--out", str(out_dir))
    assert code == 2 and needle in err and not out_dir.exists()
