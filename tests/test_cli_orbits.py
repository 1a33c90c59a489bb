"""``jaxgear orbits``: JSON structure, folds where the branch turns back, stability against an
independent march, --out files, and bad input (a message naming the option; nothing written).

The case: train A, 200 N m, That = 0.3, Ze = 12, the motor ripple alone (--excitation ripple,
a period of one ripple cycle) with the smooth backlash law, 6900-7200 rpm: the lower branch of
the Fig. 2 jump region up to its fold near 7109 rpm, then the unstable middle branch back down
out of the band. The command runs once for the module (``shared``: text, JSON file, --out
files, fold gradient and fold curve), and once by harmonic balance.
"""

import contextlib
import csv
import io
import json
import sys
import types

import jax.numpy as jnp
import numpy as np
import pytest

import jaxgear as jg
from jaxgear.cli import main

CASE = ("orbits", "--train", "A", "--torque", "200", "--ripple", "0.3", "--ze", "12",
        "--excitation", "ripple", "--backlash", "smooth")
BAND = ("--rpm", "6900:7200")
NUMERICS = ("--fold-gradient", "I1,ripple", "--fold-curve", "ripple:0.26:0.3:0.02")


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _run_spied(argv):
    """(exit code, stdout, stderr, {problem, response}) of one in-process run, with the
    library's frequency_response spied on: the tests march its orbits and replay its response."""
    from jaxgear.analysis import response as resp

    seen, real = {}, resp.frequency_response

    def spy(problem, *args, **kwargs):
        seen["problem"] = problem
        seen["response"] = real(problem, *args, **kwargs)
        return seen["response"]

    buf, err = io.StringIO(), io.StringIO()
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(buf), contextlib.redirect_stderr(err):
        mp.setattr(resp, "frequency_response", spy)
        code = main(list(argv))
    return code, buf.getvalue(), err.getvalue(), seen


@pytest.fixture(scope="module")
def shared(tmp_path_factory):
    """The base case, once for the module: the text summary on stdout, the payload in
    --out's orbits.json (the --json structure), the files, --fold-gradient and --fold-curve."""
    out_dir = tmp_path_factory.mktemp("orbits") / "out"
    code, out, err, seen = _run_spied(CASE + BAND + NUMERICS + ("--sweep-points", "4", "--out", str(out_dir)))
    assert code == 0, err
    return types.SimpleNamespace(text=out, out_dir=out_dir, json=json.loads((out_dir / "orbits.json").read_text()),
                                 **seen)


@pytest.fixture(scope="module")
def base(shared):
    return shared.json


def _multipliers_by_marching(problem, branch, i):
    """Floquet multipliers of orbit i of ``branch`` over one ripple period from differences of
    diffrax's adaptive Tsit5 (jg.simulate, rtol 1e-11) started on it and on 2 n nudged states:
    neither the RK4 map the orbits solve nor its forward-mode derivatives. (Harmonic balance
    balances over the 20.5-revolution period of every order, 246 ripple periods.)"""
    rpm = float(branch.values[i])
    system, _, _ = problem.at(jnp.asarray(rpm))
    tau = 60.0 * jg.period_revolutions(system, problem.model) / rpm
    y0 = np.asarray(branch.states[i])
    n = y0.size // 2
    nudge = np.r_[np.full(n, 1e-12), np.full(n, 1e-8)]          # 1e-6 of 1 um and of 1e-2 m/s

    def end(y):
        h = jg.simulate(system, problem.model, rpm, tau * (1 + 1e-9), y0=y, sample_rate_hz=4 / tau,
                        rtol=1e-11, atol=1e-11)
        return np.asarray(h.final_state)

    base = end(y0)
    jac = np.stack([(end(y0 + nudge[j] * np.eye(2 * n)[j]) - base) / nudge[j] for j in range(2 * n)], axis=1)
    return np.linalg.eigvals(jac)


def _check_stability_by_marching(shared, payload, periods_per_orbit=1):
    """Every fourth point of the branch, away from the fold (where |mu| -> 1): the largest
    multiplier of the marched period map against the reported one (to 2 %: the RK4 error of the
    shooting's steps), and the JSON's stability flag against it. ``periods_per_orbit``: ripple
    periods in the problem's period (its multipliers are the marched ones to that power)."""
    branch = shared.response.branches[0]
    stable = np.asarray(payload["branch"]["stable"])
    np.testing.assert_array_equal(branch.stable, stable)          # the JSON reports this branch
    fold = [b.value for b in branch.bifurcations if b.kind == "fold"][0]
    picks = [i for i in range(0, len(stable), 4) if abs(branch.values[i] - fold) > 5.0]
    assert len(picks) >= 4 and stable[picks].any() and not stable[picks].all()
    for i in picks:
        marched = float(np.max(np.abs(_multipliers_by_marching(shared.problem, branch, i))))
        reported = float(np.max(np.abs(branch.multipliers[i]))) ** (1.0 / periods_per_orbit)
        assert reported == pytest.approx(marched, rel=0.02), (branch.values[i], reported, marched)
        assert stable[i] == (marched < 1.0), (branch.values[i], marched)


def test_json_structure(base):
    assert set(base) == {"branch", "branches", "bifurcations", "notes", "fold_gradient", "fold_curve", "timing_s"}
    assert base["branches"] == [base["branch"]] and base["branch"]["end"] == "range"   # one branch crosses
    assert base["notes"] == [] and all(b["branch"] == "from start" for b in base["bifurcations"])
    br = base["branch"]
    assert set(br) == {"label", "end", "rpm", "rms_um", "stable", "multipliers"}
    p = len(br["rpm"])
    assert p >= 5
    assert br["rpm"][0] == pytest.approx(6900.0)
    assert np.asarray(br["rms_um"]).shape == (p, 2)                 # q1, q2 (um)
    assert all(isinstance(s, bool) for s in br["stable"]) and len(br["stable"]) == p
    mu = np.asarray(br["multipliers"])
    assert mu.shape == (p, 4, 2)                                    # 2 n multipliers, [re, im]
    assert set(base["timing_s"]) == {"total", "compile"}
    assert base["timing_s"]["total"] >= base["timing_s"]["compile"] >= 0
    for b in base["bifurcations"]:
        graze = {"mesh", "flank", "extreme"} if b["type"] == "grazing" else set()
        assert set(b) == {"type", "rpm", "rms_um", "branch"} | graze
        assert b["type"] in ("fold", "period-doubling", "neimark-sacker", "limit", "grazing")
        assert len(b["rms_um"]) == 2
        if graze:
            assert b["mesh"] in ("m1", "m2") and b["flank"] in ("drive", "back") and b["extreme"] in ("min", "max")
    # rms in um: the lower branch at 6900 rpm is a few um (sweep: 5.03 um)
    assert 3.0 < br["rms_um"][0][0] < 8.0


def test_folds_lie_where_the_branch_turns_back(base):
    rpm = np.asarray(base["branch"]["rpm"])
    q1 = np.asarray(base["branch"]["rms_um"])[:, 0]
    d = np.diff(rpm)
    turns = [i for i in range(1, d.size) if d[i - 1] * d[i] < 0]  # point i is the sampled extreme
    folds = [b for b in base["bifurcations"] if b["type"] == "fold"]
    assert len(turns) == 1 and len(folds) == len(turns)
    for i, f in zip(turns, folds):
        reach = max(abs(d[i - 1]), abs(d[i]))
        assert abs(f["rpm"] - rpm[i]) < reach
        # the fold is the extreme: beyond the sampled turning point, in the direction of travel
        assert (f["rpm"] - rpm[i]) * np.sign(d[i - 1]) > -1e-6 * rpm[i]
        lo, hi = q1[i - 1:i + 2].min(), q1[i - 1:i + 2].max()
        assert lo - 1e-6 <= f["rms_um"][0] <= hi + 1e-6
    assert folds[0]["rpm"] == pytest.approx(7109.1, abs=2.0)      # the upper jump of the S-curve


def test_stable_flags_agree_with_an_independent_march(shared, base):
    _check_stability_by_marching(shared, base)
    # stability is lost at the fold, and only there: the lower branch, then the middle one
    stable = np.asarray(base["branch"]["stable"])
    i = int(np.argmax(~stable))
    rpm = np.asarray(base["branch"]["rpm"])
    fold = [b["rpm"] for b in base["bifurcations"] if b["type"] == "fold"][0]
    assert stable[:i].all() and not stable[i:].any() and abs(rpm[i] - fold) < abs(rpm[i] - rpm[0])


def test_text_summary(shared):
    out = shared.text
    assert "fold 1 at 7109" in out and " stable, " in out and " unstable" in out
    assert "shooting" in out and "motor ripple only" in out and "time " in out
    assert "fold gradients" in out and "fold curve over ripple" in out
    assert "wrote " in out and "orbits.json" in out


def test_out_writes_the_files(shared):
    out_dir, printed = shared.out_dir, shared.json
    names = sorted(p.name for p in out_dir.iterdir())
    assert names == ["branch.csv", "branch.png", "fold_curve.png", "multipliers.png", "orbits.json"]
    rows = list(csv.DictReader(io.StringIO((out_dir / "branch.csv").read_text())))
    assert list(rows[0]) == ["branch", "rpm", "rms_m1_um", "rms_m2_um", "stable", "mu_max"]
    assert {r["branch"] for r in rows} == {"1"}
    assert len(rows) == len(printed["branch"]["rpm"])
    np.testing.assert_allclose([float(r["rpm"]) for r in rows], printed["branch"]["rpm"], rtol=1e-9)
    assert [r["stable"] == "1" for r in rows] == printed["branch"]["stable"]
    mu = np.asarray(printed["branch"]["multipliers"])
    np.testing.assert_allclose([float(r["mu_max"]) for r in rows],
                               np.hypot(mu[..., 0], mu[..., 1]).max(axis=1), rtol=1e-8)
    for png in ("branch.png", "multipliers.png", "fold_curve.png"):
        assert (out_dir / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_continue_in_ripple_uses_its_name(capsys):
    code, out, err = run(capsys, *CASE, "--rpm", "7000", "--continue-in", "ripple", "--range",
                         "0.2:0.3", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert set(d["branch"]) == {"label", "end", "ripple", "rms_um", "stable", "multipliers"}
    r = np.asarray(d["branch"]["ripple"])
    assert r[0] == pytest.approx(0.2) and r.max() >= 0.3
    q1 = np.asarray(d["branch"]["rms_um"])[:, 0]
    assert np.all(np.diff(q1[np.argsort(r)]) > 0)                 # more ripple, more response


def test_solver_error_exit_status(capsys, tmp_path):
    out_dir = tmp_path / "o"
    code, out, err = run(capsys, *CASE, *BAND, "--max-points", "3", "--out", str(out_dir))
    assert code == 3
    assert "solver error" in err and "--max-points" in err
    assert out == "" and not out_dir.exists()


@pytest.mark.parametrize("argv, needle", [
    (("--rpm", "7200:7200"), "--rpm '7200:7200': the range is empty"),
    (("--rpm", "7000"), "--rpm '7000': continuing in rpm needs the speed range"),
    (("--rpm", "6900:abc"), "--rpm '6900:abc': stop 'abc' is not a number"),
    (("--rpm", "-100:7000"), "--rpm '-100:7000': speeds must be > 0"),
    (("--rpm", "6900:7000", "--range", "0:0.3"), "--range '0:0.3': needs --continue-in"),
    (("--rpm", "7000", "--continue-in", "ripple"), "--continue-in ripple: give the range"),
    (("--rpm", "6900:7000", "--continue-in", "ripple", "--range", "0.1:0.3"),
     "--rpm '6900:7000': continuing in another parameter"),
    (("--rpm", "7000", "--continue-in", "nosuch", "--range", "0:1"), "--continue-in 'nosuch'"),
    (("--rpm", "7000", "--continue-in", "ripple", "--range=-0.1:0.3"), "--range '-0.1:0.3'"),
    (("--rpm", "7000", "--continue-in", "ripple", "--range", "0.3:0.3"), "--range '0.3:0.3': the range is empty"),
    (BAND + ("--fold-curve", "ripple:0"), "--fold-curve 'ripple:0': write NAME:A:B[:STEP]"),
    (BAND + ("--fold-curve", "ripple:0:0.3:-0.1"), "--fold-curve 'ripple:0:0.3:-0.1': step"),
    (BAND + ("--fold-curve", "ripple:0:x"), "--fold-curve 'ripple:0:x': stop 'x' is not a number"),
    (BAND + ("--fold-curve", "bogus:0:1"), "--fold-curve 'bogus'"),
    (BAND + ("--fold-curve", "rpm:0:1"), "--fold-curve 'rpm:0:1'"),
    (BAND + ("--fold-gradient", "I1,,ze"), "--fold-gradient 'I1,,ze': an empty name"),
    (BAND + ("--fold-gradient", "I1,bogus"), "--fold-gradient 'bogus'"),
    (BAND + ("--fold-gradient", "rpm"), "--fold-gradient 'rpm'"),
    (BAND + ("--steps-per-cycle", "2"), "--steps-per-cycle 2"),
    (("--rpm", "7000", "--continue-in", "ripple", "--range", "0.1:0.3", "--fold-curve", "I1:0.01:0.02"),
     "--fold-curve 'I1:0.01:0.02': traces fold speeds, so it needs --continue-in rpm"),
])
def test_bad_input_names_the_option(capsys, tmp_path, argv, needle):
    out_dir = tmp_path / "never"
    code, out, err = run(capsys, *CASE, *argv, "--out", str(out_dir))
    assert code == 2
    assert needle in err, err
    assert err.startswith("jaxgear orbits: error: ") and err.count("\n") == 1
    assert out == "" and not out_dir.exists()


def test_no_excitation_left(capsys, tmp_path):
    code, out, err = run(capsys, "orbits", "--excitation", "ripple", *BAND, "--out", str(tmp_path / "x"))
    assert code == 2 and "--excitation ripple (no --ripple)" in err
    assert not (tmp_path / "x").exists()


@pytest.fixture
def fake_folds(monkeypatch):
    """A stand-in jaxgear.analysis.folds: the command's plumbing, independent of the numerics."""
    calls = {}

    def fold_gradient(problem, fold, names):
        calls.setdefault("gradient", []).append((fold.value, list(names)))
        return {n: float(k + 1) for k, n in enumerate(names)}

    def fold_curve(problem, folds, name, values):
        calls["curve"] = (len(folds), name, np.asarray(values))
        f = np.array([[folds[0].value - 1000 * v] for v in values])
        f[-1, 0] = np.nan
        return types.SimpleNamespace(name=name, values=np.asarray(values), folds=f, cusp=0.275)

    mod = types.ModuleType("jaxgear.analysis.folds")
    mod.fold_gradient, mod.fold_curve = fold_gradient, fold_curve
    monkeypatch.setitem(sys.modules, "jaxgear.analysis.folds", mod)
    return calls


def test_fold_gradient_and_curve_plumbing(capsys, tmp_path, monkeypatch, fake_folds, shared):
    """The command's plumbing with stand-in numerics: the folds module faked, and the shared
    run's response replayed instead of a second continuation."""
    from jaxgear.analysis import response as resp

    monkeypatch.setattr(resp, "frequency_response", lambda problem, *a, **k: shared.response)
    out_dir = tmp_path / "fc"
    code, out, err = run(capsys, *CASE, *BAND, "--fold-gradient", "I1,I23,ze,ripple,torque",
                         "--fold-curve", "ripple:0.2:0.3", "--sweep-points", "0", "--json",
                         "--out", str(out_dir))
    assert code == 0, err
    d = json.loads(out)
    assert json.loads((out_dir / "orbits.json").read_text()) == d      # --json prints what --out writes
    assert d["branch"] == shared.json["branch"]
    assert list(d) == ["branch", "branches", "bifurcations", "notes", "fold_gradient", "fold_curve", "timing_s"]
    folds = [b for b in d["bifurcations"] if b["type"] == "fold"]
    assert len(d["fold_gradient"]) == len(folds) == 1
    g = d["fold_gradient"][0]
    assert set(g) == {"rpm", "gradient"} and g["rpm"] == folds[0]["rpm"]
    assert g["gradient"] == {"I1": 1.0, "I23": 2.0, "ze": 3.0, "ripple": 4.0, "torque": 5.0}
    # the library gets the names it can set on the train (short names resolved to dotted ones)
    assert fake_folds["gradient"][0][1] == ["body.g1.inertia", "body.g23.inertia", "motor.ze",
                                            "motor.ripple.1", "motor.torque"]
    fc = d["fold_curve"]
    assert set(fc) == {"parameter", "values", "folds_rpm", "cusp"}
    assert fc["parameter"] == "ripple" and fc["cusp"] == 0.275
    np.testing.assert_allclose(fc["values"], np.linspace(0.2, 0.3, 13))     # default step /12
    assert len(fc["folds_rpm"]) == 13 and fc["folds_rpm"][-1] == [None]      # NaN -> null
    assert (out_dir / "fold_curve.png").exists()
    assert sorted(p.name for p in out_dir.iterdir()) == ["branch.csv", "branch.png", "fold_curve.png",
                                                         "multipliers.png", "orbits.json"]


def test_fold_curve_values_with_a_step():
    from jaxgear.cli.orbits import parse_fold_curve

    name, v = parse_fold_curve("ripple:0:0.3:0.1")
    assert name == "ripple"
    np.testing.assert_allclose(v, [0.0, 0.1, 0.2, 0.3])
    _, v = parse_fold_curve("body.g1.inertia:0.02:0.01:0.004")       # downwards, B included
    np.testing.assert_allclose(v, [0.02, 0.016, 0.012, 0.01])
    _, v = parse_fold_curve("ripple:0:0.3")
    assert v.size == 13 and v[-1] == 0.3


def test_fold_gradient_and_curve_numerics(base):
    """With the real jaxgear.analysis.folds."""
    import jaxgear.analysis.folds  # noqa: F401  (it exists: a missing module is an error, not a skip)

    d = base
    (g,) = d["fold_gradient"]
    assert set(g["gradient"]) == {"I1", "ripple"}
    assert all(np.isfinite(v) for v in g["gradient"].values())
    # more ripple moves the upper jump (the lower branch's fold) down in speed
    assert g["gradient"]["ripple"] < 0
    fc = d["fold_curve"]
    np.testing.assert_allclose(fc["values"], [0.26, 0.28, 0.30])
    f = np.array([[np.nan if x is None else x for x in row] for row in fc["folds_rpm"]])
    assert f.shape == (3, 1)
    assert f[-1, 0] == pytest.approx(g["rpm"], abs=1.0)            # the branch's fold at 0.3
    slope = (f[-1, 0] - f[-2, 0]) / 0.02
    assert slope == pytest.approx(g["gradient"]["ripple"], rel=0.2)


@pytest.fixture(scope="module")
def hbm():
    """The base case by harmonic balance, once for the module: (JSON, {problem, response})."""
    code, out, err, seen = _run_spied(CASE + BAND + ("--method", "hbm", "--json"))
    assert code == 0, err
    return types.SimpleNamespace(json=json.loads(out), **seen)


def test_harmonic_balance_finds_the_same_fold(hbm, base):
    d = hbm.json
    assert set(d["branch"]) == {"label", "end", "rpm", "rms_um", "stable", "multipliers"}
    folds = [b["rpm"] for b in d["bifurcations"] if b["type"] == "fold"]
    ref = [b["rpm"] for b in base["bifurcations"] if b["type"] == "fold"]
    assert len(folds) == len(ref) == 1
    assert folds[0] == pytest.approx(ref[0], abs=1.0)       # shooting vs harmonic balance
    assert d["branch"]["rms_um"][0][0] == pytest.approx(base["branch"]["rms_um"][0][0], rel=1e-3)
    _check_stability_by_marching(hbm, d, periods_per_orbit=246)      # its flags against a diffrax march


def test_harmonic_balance_middle_branch_is_unstable(hbm):
    rpm = np.asarray(hbm.json["branch"]["rpm"])
    fold = [b["rpm"] for b in hbm.json["bifurcations"] if b["type"] == "fold"][0]
    after = np.arange(rpm.size) > int(np.argmax(rpm))         # past the turning point
    assert not np.any(np.asarray(hbm.json["branch"]["stable"])[after]), fold


def test_progress_on_a_terminal_only():
    from jaxgear.cli.orbits import orbit_progress

    class Tty(io.StringIO):
        def isatty(self):
            return True

    assert orbit_progress("x", io.StringIO()) is None
    s = Tty()
    p = orbit_progress("orbits", s)
    p(3, 7000.5)
    p.finish()
    assert s.getvalue().startswith("\rorbits: 3 points, at 7000.5") and s.getvalue().endswith("\n")
