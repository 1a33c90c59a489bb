"""The command line under a new user's hands: Ctrl-C, bad --out, speed ranges, closed pipes,
finite-difference checks where the derivative is zero, and units in what it writes."""

import csv
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from jaxgear import ParameterError
from jaxgear.cli import main

# what the console script runs, with Python's SIGINT handler even where the test runner was
# started with SIGINT ignored (a background job)
CONSOLE = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler);"
           " from jaxgear.cli import main; sys.exit(main())")


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _console(argv, **kw):
    """``jaxgear ARGV`` as its own process."""
    return subprocess.Popen([sys.executable, "-c", CONSOLE] + list(argv), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, **kw)


def _wait_ready(p, ready, timeout=300.0):
    """Wait until process ``p`` has reached the test hook's point (jaxgear.cli.common.reached:
    the command line appends a line to the file ``ready`` there)."""
    t0 = time.monotonic()
    while not (ready.exists() and ready.read_text().strip()):
        assert p.poll() is None, "the command finished before it reached its test hook"
        assert time.monotonic() - t0 < timeout, "the command never reached its test hook"
        time.sleep(0.05)


# ---- 1. Ctrl-C --------------------------------------------------------------------------
@pytest.mark.parametrize("argv, point", [
    # two lanes in two threads (up and down): the hook fires in a lane after the first
    # compiled chunk, the other lane integrating on
    (["sweep", "--rpm", "4000:20000:20", "--direction", "both"], "sweep"),
    # one thread: the hook just before the integration (a single long XLA call)
    (["simulate", "--rpm", "5000", "--duration", "20"], "simulate"),
], ids=["sweep-two-threads", "simulate"])
def test_interrupt_stops_cleanly(tmp_path, argv, point):
    """SIGINT in the middle of the run, at the command's test hook (TEST_READY_ENV; not after
    a guess of CPU time), which holds the run there for 120 s with SIGINT blocked in the
    thread running the command, as a long XLA call does: exit 130, one line on stderr, no
    traceback, no abort, nothing written, and at once (not at the end of the hold: the
    main thread answers Ctrl-C while the command's thread cannot)."""
    from jaxgear.cli.common import TEST_HOLD_ENV, TEST_READY_ENV

    work = tmp_path / "work"
    work.mkdir()
    ready = tmp_path / "ready.txt"
    out_dir = work / "out"
    env = {**os.environ, TEST_READY_ENV: str(ready), TEST_HOLD_ENV: "120"}
    p = _console(argv + ["--out", str(out_dir)], cwd=work, env=env)
    try:
        _wait_ready(p, ready)
        assert ready.read_text().splitlines() == [point]
        p.send_signal(signal.SIGINT)
        t0 = time.monotonic()
        out, err = p.communicate(timeout=60)
        latency = time.monotonic() - t0
    finally:
        if p.poll() is None:       # a failed run: do not leave it holding or computing
            p.kill()
            p.communicate()
    err = err.decode()
    assert p.returncode == 130, err
    assert err.splitlines() == [f"jaxgear {argv[0]}: interrupted"]
    assert "Traceback" not in err and "terminate" not in err
    assert out == b""
    assert not out_dir.exists() and [x.name for x in work.iterdir()] == []
    assert latency < 10.0          # the hold (a busy XLA call) lasts 120 s


def test_interrupt_in_process_returns_130(capsys, monkeypatch):
    """Called with a list (tests, notebooks), an interrupt returns 130 with the same line."""
    from jaxgear.cli import app

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(app, "cmd_modes", interrupted)
    code, out, err = run(capsys, "modes")
    assert code == 130 and out == "" and err == "jaxgear modes: interrupted\n"


def test_write_all_is_all_or_nothing(tmp_path, monkeypatch):
    """A failure half-way (here: the second file) leaves no folder, no partial set and no
    temporary folder; into an existing folder it leaves what was there."""
    from jaxgear import output

    files = {"a.csv": b"1\n", "b.png": b"png", "c.json": b"{}"}
    real = Path.write_bytes

    def failing(self, data):
        if self.name == "b.png":
            raise KeyboardInterrupt
        return real(self, data)

    monkeypatch.setattr(Path, "write_bytes", failing)
    with pytest.raises(KeyboardInterrupt):
        output.write_all(tmp_path / "new" / "deeper", files)
    assert not (tmp_path / "new" / "deeper").exists()
    assert [x for x in (tmp_path / "new").iterdir()] == []
    keep = tmp_path / "keep"
    keep.mkdir()
    (keep / "a.csv").write_text("old")
    with pytest.raises(KeyboardInterrupt):
        output.write_all(keep, files)
    assert sorted(x.name for x in keep.iterdir()) == ["a.csv"] and (keep / "a.csv").read_text() == "old"
    monkeypatch.setattr(Path, "write_bytes", real)
    paths = output.write_all(tmp_path / "new" / "deeper", files)
    assert sorted(Path(x).name for x in paths) == sorted(files)
    assert sorted(x.name for x in (tmp_path / "new").iterdir()) == ["deeper"]   # no temporary left
    assert (tmp_path / "new" / "deeper" / "c.json").read_bytes() == b"{}"
    output.write_all(keep, files)
    assert sorted(x.name for x in keep.iterdir()) == sorted(files)


# ---- 2. --out checked before any work ---------------------------------------------------------
COMMANDS_THAT_WRITE = [
    ["modes"],
    ["simulate", "--rpm", "5000"],
    ["sweep", "--rpm", "5000"],
    ["sweep", "--method", "linear", "--rpm", "5000"],
    ["transient", "--rpm", "9000"],
    ["sensitivity", "--rpm", "5000", "--objective", "rms"],
    ["ltca"],
    ["campbell"],
    ["reproduce", "fig2"],
]


@pytest.fixture
def no_work(monkeypatch):
    """Every way a command starts its work raises: building the system, the figures, the
    contact model."""
    import jaxgear.cli.app as app
    import jaxgear.cli.common as common
    import jaxgear.cli.transient as transient
    import jaxgear.contact.ltca as ltca
    import jaxgear.figures as figures

    def work(*a, **k):
        raise AssertionError("the command started its work before checking --out")

    for mod, name in ((common, "build_system"), (common, "_build_tables_system"), (app, "build_system"),
                      (figures, "run_figure"), (transient, "run_transient_figure"),
                      (figures.FigureRunner, "run_figure"), (figures.FigureRunner, "run_case"),
                      (figures.FigureRunner, "run_transient_figure"), (ltca, "solve_contact")):
        monkeypatch.setattr(mod, name, work)


@pytest.mark.parametrize("argv", COMMANDS_THAT_WRITE, ids=lambda a: "-".join(a[:3:2]))
@pytest.mark.parametrize("below", [False, True], ids=["file", "below-a-file"])
def test_out_on_a_file_is_refused_before_any_work(capsys, tmp_path, no_work, argv, below):
    f = tmp_path / "results.txt"
    f.write_text("keep")
    target = f / "run" if below else f
    code, out, err = run(capsys, *argv, "--out", str(target))
    assert code == 2 and out == ""
    assert len(err.splitlines()) == 1 and f"--out {target}" in err and "Traceback" not in err
    assert f.read_text() == "keep" and [x.name for x in tmp_path.iterdir()] == ["results.txt"]


def test_out_in_a_read_only_folder_is_refused(capsys, tmp_path, monkeypatch, no_work):
    """A folder the user may not write to (os.access says so: patched, since root may write
    anywhere and CI runs as root) is refused up front, naming --out."""
    ro = tmp_path / "ro"
    ro.mkdir()
    real = os.access

    def access(path, mode, *a, **k):
        if Path(path) == ro and mode & os.W_OK:
            return False
        return real(path, mode, *a, **k)

    monkeypatch.setattr(os, "access", access)
    code, out, err = run(capsys, "modes", "--out", str(ro / "m"))
    assert code == 2 and out == "" and len(err.splitlines()) == 1
    assert f"--out {ro / 'm'}: {ro} is not writable" in err and not (ro / "m").exists()


def test_a_write_that_fails_is_one_line(capsys, tmp_path, monkeypatch):
    """The check passes but the write fails (a full disk, permissions that os.access does not
    see): exit 2, one line naming the file and the reason, no traceback, nothing left."""
    def refuse(self, data):
        raise PermissionError(13, "Permission denied", str(self))

    monkeypatch.setattr(Path, "write_bytes", refuse)
    code, out, err = run(capsys, "modes", "--out", str(tmp_path / "m"))
    assert code == 2 and out == "" and len(err.splitlines()) == 1
    assert err.startswith("jaxgear modes: error: --out ") and "Permission denied" in err
    assert "Traceback" not in err and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("umask", [0o022, 0o027, 0o002])
def test_new_out_folder_follows_the_umask(tmp_path, umask):
    """A new --out folder gets the mode mkdir gives under the umask (0755 under 022), not
    the 0700 of a temporary folder; its files likewise (0644 under 022)."""
    from jaxgear.output import write_all

    old = os.umask(umask)
    try:
        write_all(tmp_path / "new", {"a.csv": b"1\n"})
        (tmp_path / "by_mkdir").mkdir()
    finally:
        os.umask(old)
    mode = (tmp_path / "new").stat().st_mode & 0o777
    assert mode == 0o777 & ~umask == (tmp_path / "by_mkdir").stat().st_mode & 0o777
    assert (tmp_path / "new" / "a.csv").stat().st_mode & 0o777 == 0o666 & ~umask


def test_reproduce_default_out_is_checked(capsys, tmp_path, monkeypatch, no_work):
    """reproduce writes to ./figures by default: a file of that name is refused up front."""
    monkeypatch.chdir(tmp_path)
    Path("figures").write_text("not a folder")
    code, _, err = run(capsys, "reproduce", "fig2")
    assert code == 2 and "--out figures" in err


# ---- 3. finite differences where the derivative is zero -----------------------------------
def test_check_fd_is_absolute_where_the_derivative_vanishes(capsys):
    """dJ/db1 = 0 while mesh 1 never leaves contact (ripple 0, 5000 rpm: the backlash never
    enters the motion): the comparison is absolute there (no 1e283 'relative' difference),
    relative for I1, and the two methods agree."""
    from jaxgear.cli.sensitivity import FD_NEGLIGIBLE, text_report

    code, out, _ = run(capsys, "sensitivity", "--check-fd", "--wrt", "b1,I1", "--rpm", "5000",
                       "--objective", "rms", "--branch", "equilibrium", "--measure-revs", "1",
                       "--steps-per-cycle", "8", "--mode", "forward", "--json")
    assert code == 0
    p = json.loads(out)
    assert p["separation"] is False and p["unit"] == "m"
    J, b1 = p["objective"], p["values"]["b1"]
    for d in (p["gradient"]["b1"], p["finite_difference"]["b1"]):      # physics: zero
        assert abs(b1 * d) <= FD_NEGLIGIBLE * J
    assert p["fd_difference_kind"] == {"b1": "abs", "I1": "rel"}
    assert p["fd_relative_difference"]["b1"] is None
    assert p["fd_absolute_difference"]["b1"] * b1 <= 1e-6 * J
    assert p["fd_relative_difference"]["I1"] < 1e-3
    assert p["parameter_units"] == {"b1": "m", "I1": "kg m^2"}
    text = text_report(p)
    row = next(r for r in text.splitlines() if r.strip().startswith("b1"))
    assert row.endswith(" abs") and "e+" not in row.split()[-2]
    assert next(r for r in text.splitlines() if r.strip().startswith("I1")).endswith(" rel")
    # J and dJ/dp are in the same, stated units
    assert f"J = {J:.6g} m ({J * 1e6:.6g} um)" in text and "dJ/dp (m/unit)" in text


# ---- 4. a record that cannot fit ---------------------------------------------------------------
def test_simulate_refuses_a_record_that_cannot_fit(capsys):
    code, out, err = run(capsys, "simulate", "--rpm", "5000", "--duration", "1e6")
    assert code == 2 and out == ""
    assert "duration = 1e+06 s" in err and "2 GiB" in err and "at most" in err and "TB" in err
    assert len(err.splitlines()) == 1


# ---- 6. a reader that closes the pipe early -----------------------------------------------
@pytest.mark.parametrize("argv", [["config"], ["modes", "--json"]], ids=["config", "modes"])
def test_closed_pipe_is_quiet(argv):
    """``jaxgear ... | head -c 0``: the reader has gone before the output is written."""
    p = _console(argv)
    p.stdout.close()
    _, err = p.communicate(timeout=120)
    assert p.returncode == 141, err
    assert err == b""


# ---- 7. what the files and JSON say ---------------------------------------------------------------
def test_csv_bytes_writes_text_columns():
    from jaxgear.output import csv_bytes

    text = csv_bytes({"rpm": np.array([4000.0, 4100.5]), "motion1": ["NI", "DSI"],
                      "n": np.array([1, 2])}).decode()
    assert text == "rpm,motion1,n\n4000,NI,1\n4100.5,DSI,2\n"
    rows = list(csv.DictReader(io.StringIO(text)))
    assert [r["motion1"] for r in rows] == ["NI", "DSI"] and float(rows[1]["rpm"]) == 4100.5
    with pytest.raises(ValueError, match="rows"):
        csv_bytes({"a": [1.0, 2.0], "b": [1.0]})
    with pytest.raises(ValueError, match="comma"):
        csv_bytes({"a": ["x,y"]})


def test_csv_keeps_ten_digits():
    from jaxgear.output import csv_bytes

    x = np.array([1.234567890123e-7, -3.0e12])
    back = np.loadtxt(io.StringIO(csv_bytes({"x": x}).decode()), skiprows=1)
    np.testing.assert_allclose(back, x, rtol=1e-9)


def test_ltca_json_keys_name_their_units(capsys):
    code, out, _ = run(capsys, "ltca", "--train", "B", "--json")
    assert code == 0
    d = json.loads(out)
    assert set(d) == {"kbar_n_per_um", "dbar_um", "kappa_n_per_um", "delta_um", "upsilon_um",
                      "phases_rad", "definition", "face", "stiffness_scale"}
    assert set(d["phases_rad"]) == {"phi", "psi", "theta"}
    # the settings are words and a dimensionless scale
    assert (d["definition"], d["face"], d["stiffness_scale"]) == ("tangent", "coupled", 1.0)
    # the numbers are in the units the keys name: kbar of a few hundred N/um, dbar some um
    assert 100 < d["kbar_n_per_um"] < 2000 and 1 < d["dbar_um"] < 100


def test_linear_sweep_keys_name_their_units(capsys):
    """3-DOF linear sweep: mesh deflections in um, the driveline twist in urad, apart; the
    text header names the train and says when the contact model gives the excitations."""
    code, out, _ = run(capsys, "sweep", "--method", "linear", "--model", "3dof", "--rpm", "4000:6000:1000",
                       "--json")
    d = json.loads(out)
    assert d["meshes"] == ["m1", "m2"] and d["shafts"] == ["driveline"]
    assert np.shape(d["rms_um"]) == (2, 3) and np.shape(d["shaft_rms_urad"]) == (1, 3)
    code, out, _ = run(capsys, "sweep", "--method", "linear", "--rpm", "5000", "--excitation", "ltca",
                       "--train", "B")
    assert code == 0 and "train B, 200 N m" in out.splitlines()[0] and "LTCA" in out.splitlines()[0]
    code, out, _ = run(capsys, "sweep", "--method", "linear", "--rpm", "5000")
    assert "LTCA" not in out and "the paper's tables" in out.splitlines()[0]


def test_history_columns_name_the_meshes():
    """simulate.csv / transient.csv: the paper's q1_m, F1_n ... for meshes m1, m2; a graph's
    meshes by their names (q_NAME_m, F_NAME_n, ...), as its shafts (twist_NAME_rad)."""
    from types import SimpleNamespace

    from jaxgear.output import history_columns

    def hist(names):
        n = len(names)
        return SimpleNamespace(half_backlash=np.zeros(2), q=np.zeros((3, n)), qd=np.zeros((3, n)),
                               t=np.arange(3.0), relative=np.zeros((3, 2)), force=np.zeros((3, 2)),
                               shaft_torque=np.zeros((3, n - 2)), names=names)

    paper = history_columns(hist(("m1", "m2", "driveline")), np.zeros((3, 2)))
    assert list(paper) == ["t_s", "q1_m", "q2_m", "xi_rad", "q1dot_m_s", "q2dot_m_s", "xidot_rad_s",
                           "rel1_m", "rel2_m", "F1_n", "F2_n", "T_driveline_nm", "state1", "state2"]
    graph = history_columns(hist(("sun", "ring", "axle")), np.zeros((3, 2)))
    assert list(graph) == ["t_s", "q_sun_m", "q_ring_m", "twist_axle_rad", "qdot_sun_m_s", "qdot_ring_m_s",
                           "twistdot_axle_rad_s", "rel_sun_m", "rel_ring_m", "F_sun_n", "F_ring_n",
                           "T_axle_nm", "state_sun", "state_ring"]


def test_sensitivity_units_of_dotted_names():
    """The unit column of `jaxgear sensitivity` for dotted names is the parameter's own (as
    `jaxgear config --names` lists it), not "SI"."""
    from jaxgear import config as cfg
    from jaxgear.cli.sensitivity import parameter_unit
    from jaxgear.examples import example_train
    from jaxgear.model.paths import parameter_names

    train = example_train("three-stage")
    names = parameter_names(train)
    for n in ("body.input.inertia", "mesh.m2.kbar", "shaft.driveline.stiffness", "mesh.m1.phi.1",
              "motor.ze", "damping.beta"):
        assert parameter_unit(n, train) == names[n][0]
        assert names[n][0] in cfg.describe_names(train).split(n, 1)[1].splitlines()[0]
    assert [parameter_unit(n, train) for n in ("mesh.m2.kbar", "shaft.driveline.damping")] == [
        "N/m", "N m s/rad"]
    assert parameter_unit("I1") == "kg m^2" and parameter_unit("b1") == "m"
