"""Design studies (jaxgear.study): the spec's checks, the seeded designs, the batched sweep
against the sweep it batches, the store's resume after SIGKILL and Ctrl-C (each stopped at a
known point through the runner's ``on_batch`` hook, not by the clock), ``--resume`` of a
finished store, Dask against the local executor, the report's jumps on a linear study and on
Fig. 2's, and Sobol indices of the drivetrain against a brute-force estimate.

Reduced sizes: a few designs per study (benchmarks/study_throughput.py runs the full ones).
The studies that run on train A share one compiled batch program: the parameters (I1,
ripple), both directions, batches of 2 designs, 27 speeds, and windows that count the same
steps (320 RK4 steps/rev, settle 3 rev, start 5 rev, measure 8 rev), so only the first of
them compiles. The command line is called in-process (``jaxgear.cli.main``) except where
the process is what is tested: a SIGKILL, and a reader without jaxgear.
"""

import json
import os
import selectors
import signal
import subprocess
import sys

import numpy as np
import pytest
import SALib  # noqa: F401  (the test extras: a missing one is an error, not a skip)
import xarray as xr
import zarr  # noqa: F401

import jaxgear as jg
from jaxgear import ParameterError
from jaxgear.cli import main
from jaxgear.config import apply_overrides
from jaxgear.study import store as st
from jaxgear.study.batch import design_train
from jaxgear.study.runner import run_study, study_windows
from jaxgear.study.sampling import sample_designs
from jaxgear.study.spec import parse_spec
from jaxgear.model.paths import get_value

#: 27 speeds each: the shared compiled program (the module docstring)
FIG2_RPM = "5900:7200:50"          # both folds of Fig. 2's S-curve (5965.6, 7114.0 rpm) inside
LINEAR_RPM = "3700:6300:100"       # a steep flank of the linear response near 5850 rpm


def _raw(**over):
    raw = {
        "base": {"train": "A", "torque": 200},
        "vary": {"I1": {"dist": "uniform", "low": 0.010, "high": 0.015},
                 "ripple": {"dist": "normal", "mean": 0.3, "std": 0.03}},
        "sampling": {"method": "lhs", "samples": 12, "seed": 1},
        "analysis": {"kind": "sweep", "rpm": "6000:7000:250", "ze": 12, "model": "nti",
                     "direction": "both"},
        "run": {"batch": 4},
    }
    for key, value in over.items():
        sec, _, name = key.partition("__")
        if name:
            raw[sec] = dict(raw[sec], **{name: value})
        else:
            raw[sec] = value
    return raw


def _toml(raw) -> str:
    lines = []
    for sec, tbl in raw.items():
        lines.append(f"[{sec}]")
        for k, v in tbl.items():
            if isinstance(v, dict):
                inner = ", ".join(f"{a} = {json.dumps(b)}" for a, b in v.items())
                lines.append(f'"{k}" = {{ {inner} }}')
            else:
                lines.append(f"{k} = {json.dumps(v)}")
    return "\n".join(lines) + "\n"


# ---- the spec ----------------------------------------------------------------------
def test_the_issue_spec_parses_and_counts_its_designs():
    spec = parse_spec(_raw())
    assert spec.names == ["I1", "ripple"] and spec.designs == 12
    assert spec.rpm.tolist() == [6000, 6250, 6500, 6750, 7000]
    sob = parse_spec(_raw(sampling={"method": "sobol", "samples": 16, "seed": 3}))
    assert sob.designs == 16 * (2 + 2)                                   # Saltelli, first order


@pytest.mark.parametrize("over, words", [
    ({"vary": {"Ix": {"dist": "uniform", "low": 1, "high": 2}}}, ["Ix", "unknown parameter"]),
    ({"vary": {"ripple": {"dist": "normal", "mean": 0.3, "std": -0.03}}}, ["ripple", "std = -0.03"]),
    ({"vary": {"I1": {"dist": "normal", "mean": 0.0125, "std": 0.001}}}, ["I1", "below zero", "truncnormal"]),
    ({"vary": {"I1": {"dist": "uniform", "low": -0.01, "high": 0.015}}}, ["I1", "at -0.01"]),
    ({"vary": {"I1": {"dist": "uniform", "low": 0.01, "hihg": 0.015}}}, ["I1", "'hihg'", "did you mean 'high'"]),
    ({"analysis__rpm": ""}, ["[analysis]", "rpm", "empty"]),
    ({"analysis__rpm": "7000:6000:100"}, ["[analysis]", "start <= stop"]),
    # one parser of speeds (jaxgear.speeds.parse_rpm): a list out of order or with a speed
    # twice is refused, not sorted (the rows are stored by ascending speed)
    ({"analysis__rpm": "6000,5000"}, ["study spec [analysis]: rpm '6000,5000': list the speeds ascending",
                                      "5000 rev/min comes after 6000"]),
    ({"analysis__rpm": [6000, 5000]}, ["[analysis]: rpm '6000,5000': list the speeds ascending"]),
    ({"analysis__rpm": "5000,6000,6000"}, ["[analysis]: rpm '5000,6000,6000': list the speeds ascending",
                                           "6000 rev/min comes twice"]),
    ({"sampling__method": "halton"}, ["[sampling]", "'halton'"]),
    ({"sampling": {"method": "sobol", "samples": 12}}, ["power of 2"]),
    ({"run__batchsize": 4}, ["[run]", "'batchsize'"]),
    ({"analysis__ze": 0}, ["ze", "0"]),
    ({"vary": {"b1": {"levels": [1e-5, 2e-5]}}}, ["levels", "grid"]),
    ({"analysis__folds": 40}, ["folds = 40"]),
])
def test_bad_specs_are_refused_naming_the_field(over, words):
    with pytest.raises(ParameterError) as err:
        parse_spec(_raw(**over))
    for w in words:
        assert w in str(err.value), str(err.value)


def test_a_truncated_or_lognormal_inertia_is_accepted_and_stays_positive():
    spec = parse_spec(_raw(vary={
        "I1": {"dist": "truncnormal", "mean": 0.0125, "std": 0.01, "low": 0.002},
        "I23": {"dist": "lognormal", "sigma": 0.5}}, sampling={"method": "mc", "samples": 2000, "seed": 4}))
    v = sample_designs(spec)
    assert v[:, 0].min() >= 0.002 and v[:, 1].min() > 0
    base = spec.variables[1].base                       # lognormal: median = the base value
    assert np.median(v[:, 1]) == pytest.approx(base, rel=0.05)
    assert np.std(np.log(v[:, 1])) == pytest.approx(0.5, rel=0.05)


def test_designs_are_seeded_and_latin_hypercube_stratified():
    a = sample_designs(parse_spec(_raw()))
    b = sample_designs(parse_spec(_raw()))
    assert np.array_equal(a, b)
    c = sample_designs(parse_spec(_raw(sampling__seed=2)))
    assert not np.array_equal(a, c)
    # LHS: the I1 column holds one point in each of the 12 equal strata of [0.010, 0.015]
    strata = np.floor((a[:, 0] - 0.010) / 0.005 * 12).astype(int)
    assert sorted(strata) == list(range(12))


def test_a_factor_scales_every_target_and_a_grid_is_the_full_product():
    spec = parse_spec(_raw(vary={"te": {"dist": "levels", "levels": [0.8, 1.2], "scales": ["mesh.*.delta.*"]},
                                 "b1": {"levels": [2e-5, 3e-5, 4e-5]}},
                           sampling={"method": "grid", "samples": 1}))
    v = sample_designs(spec)
    assert v.shape == (6, 2) and spec.designs == 6
    te = spec.variables[0]
    assert len(te.targets) == 6                                           # 3 harmonics x 2 meshes
    factors = {0: (te.targets, te.target_base)}
    train = design_train(spec.base, spec.names, v[-1], factors)
    for t, b0 in zip(te.targets, te.target_base):
        assert float(get_value(train, t)) == pytest.approx(1.2 * b0, rel=1e-15)
    assert float(get_value(train, "b1")) == 4e-5


# ---- the store, the batched sweep and resume -----------------------------------------
def _assert_same(a, b, rtol=1e-12):
    a, b = xr.open_zarr(a), xr.open_zarr(b)
    assert bool(a.complete.all()) and bool(b.complete.all())
    for v in ("rms", "p2p", "max_force_ratio", "separated_fraction", "force_rms", "values"):
        np.testing.assert_allclose(a[v].values, b[v].values, rtol=rtol, atol=0, err_msg=v)
    np.testing.assert_array_equal(a.motion.values, b.motion.values)
    assert a.attrs["spec_fingerprint"] == b.attrs["spec_fingerprint"]


def _files(path):
    """{relative path: (bytes, mtime in ns)} of every file under ``path``."""
    return {str(p.relative_to(path)): (p.read_bytes(), p.stat().st_mtime_ns)
            for p in sorted(path.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted run of a 7-design study in 4 batches (the last one short, padded
    to the batch size), its spec file, and the ``on_batch`` calls of the run: (k, done,
    total, the store's complete batches when called)."""
    d = tmp_path_factory.mktemp("study")
    raw = _raw(analysis__rpm=FIG2_RPM, sampling__samples=7, run={"batch": 2})
    (d / "spec.toml").write_text(_toml(raw))
    calls = []

    def on_batch(k, done, total):
        calls.append((k, done, total, st.completed_batches(d / "ref.zarr", 7, 2).tolist()))

    run = run_study(jg.read_study_spec(d / "spec.toml"), d / "ref.zarr", on_batch=on_batch)
    assert run.complete and run.computed == 7 and run.batches == 4
    return d, d / "ref.zarr", calls


def test_on_batch_is_called_once_the_store_is_in_place_then_after_each_commit(reference):
    _, _, calls = reference
    assert calls[0] == (None, 0, 7, [False] * 4)                     # the store in place, no batch written
    ks = [c[0] for c in calls[1:]]
    assert sorted(ks) == [0, 1, 2, 3]
    sizes = {0: 2, 1: 2, 2: 2, 3: 1}
    assert [c[1] for c in calls[1:]] == np.cumsum([sizes[k] for k in ks]).tolist()
    for j, (k, _, total, flags) in enumerate(calls[1:]):            # batch k committed when called, and
        assert total == 7 and flags == [b in ks[:j + 1] for b in range(4)]   # only those called before


def test_a_batch_gives_what_the_sweep_gives_for_each_design(reference):
    """Design 0 and design 6 (alone in the last batch, padded with copies of itself) of
    the store against ``sweep_continuation`` of each design alone."""
    d, ref, _ = reference
    spec = jg.read_study_spec(d / "spec.toml")
    ds = xr.open_zarr(ref)
    values = ds["values"].values
    np.testing.assert_array_equal(values, sample_designs(spec))
    windows = study_windows(spec, values)
    for i in (0, 6):
        system = apply_overrides(spec.base, [f"I1={float(values[i, 0])!r}", f"ripple={float(values[i, 1])!r}"])
        sweep = jg.sweep_continuation(system, spec.make_model(), spec.rpm, windows=windows)
        for k, lab in enumerate(("up", "down")):
            np.testing.assert_allclose(ds.rms.values[i, k], sweep[lab].rms, rtol=1e-12, atol=0)
            np.testing.assert_allclose(ds.max_force_ratio.values[i, k], sweep[lab].max_force_ratio, rtol=1e-12)
            np.testing.assert_array_equal(ds.motion.values[i, k], sweep[lab].motion)


# A child that runs the reference study two batches at a time and, once the first batch is
# committed, prints its index and holds the run there (the other batch still running in
# its thread) until it is killed.
HOLD_AFTER_FIRST_BATCH = """
import sys, threading
import jaxgear as jg
from jaxgear.study.runner import run_study

def on_batch(k, done, total):
    if k is not None:
        print(f"committed {k}", flush=True)
        threading.Event().wait()

run_study(jg.read_study_spec(sys.argv[1]), sys.argv[2], jobs=2, on_batch=on_batch)
"""


def _line(proc, deadline=600):
    """The child's next line of stdout; the deadline only bounds a failure (a hung child)."""
    sel = selectors.DefaultSelector()
    sel.register(proc.stdout, selectors.EVENT_READ)
    if not sel.select(deadline):
        proc.kill()
        raise AssertionError("the child printed nothing")
    line = proc.stdout.readline()
    if not line:
        raise AssertionError(f"the child ended early: {proc.communicate()}")
    return line


def test_sigkill_mid_run_then_resume_equals_an_uninterrupted_run(reference, capsys):
    d, ref, _ = reference
    store = d / "killed.zarr"
    proc = subprocess.Popen([sys.executable, "-c", HOLD_AFTER_FIRST_BATCH, str(d / "spec.toml"), str(store)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    k = int(_line(proc).split()[1])
    proc.send_signal(signal.SIGKILL)                   # a batch committed, the next one in flight
    proc.communicate()
    assert proc.returncode == -signal.SIGKILL
    done = st.completed_batches(store, 7, 2)
    assert done.tolist() == [j == k for j in range(4)]
    ds = xr.open_zarr(store)
    # every design of an unfinished batch is marked so (its rows NaN, or the values of a
    # batch killed between its rows and its flags: either way not complete)
    assert int((~ds.complete.values).sum()) == 5
    assert np.all(np.isfinite(ds.rms.values[ds.complete.values]))
    # a batch left half-written: rows of a missing batch filled, its flags not set
    m = int(np.flatnonzero(~done)[0])
    half = {name: np.full(ds[name].isel(design=slice(0, 2)).shape, 7, st.METRICS[name][4]) for name in st.METRICS}
    xr.Dataset({n: (("design", "branch", "rpm", st.METRICS[n][0]), v) for n, v in half.items()}).to_zarr(
        store, region={"design": slice(2 * m, 2 * m + 2)})
    capsys.readouterr()
    assert main(["study", str(d / "spec.toml"), "--out", str(store), "--resume", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["done_before"] == 2 and info["computed"] == 5 and info["complete"]
    _assert_same(store, ref)


def test_ctrl_c_stops_after_the_running_batch_and_resume_finishes(reference, monkeypatch, capsys):
    """The console script's path (``main()`` with no arguments: the command in a worker
    thread, Ctrl-C answered in the main thread): a real SIGINT once the first batch is
    committed, while the second one (two threads) runs. The run finishes that one, starts
    no other, and says how to go on; ``--resume`` completes the store."""
    from jaxgear.study import runner

    d, ref, _ = reference
    store = d / "interrupted.zarr"
    real = runner.run_study
    committed = []

    def run_with_a_ctrl_c(*args, **kw):
        stop = kw["stop"]                        # the run's own stop event, made by the command line

        def on_batch(k, done, total):
            if k is None:
                return
            committed.append(k)
            if len(committed) == 1:
                os.kill(os.getpid(), signal.SIGINT)
                assert stop.wait(120), "the command line's Ctrl-C handler did not set the run's stop event"

        return real(*args, on_batch=on_batch, **kw)

    monkeypatch.setattr(runner, "run_study", run_with_a_ctrl_c)
    monkeypatch.setattr(sys, "argv", ["jaxgear", "study", str(d / "spec.toml"), "--out", str(store), "--jobs", "2"])
    # Python's own SIGINT handler, even where the test runner was started with SIGINT
    # ignored (a background job: its children inherit the ignored SIGINT)
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        code = main()
    finally:
        signal.signal(signal.SIGINT, old)
    out, err = capsys.readouterr()
    assert code == 130, err
    assert "stopping after the running batch" in err and "--resume" in out
    assert len(committed) == 2
    done = st.completed_batches(store, 7, 2)
    # the batch that signalled and the one running beside it were kept, no new one began
    assert done.sum() == 2 and set(np.flatnonzero(done)) == set(committed)
    ds = xr.open_zarr(store)
    assert int(ds.complete.values.sum()) == int(sum(2 if k < 3 else 1 for k in committed))
    assert np.all(np.isfinite(ds.rms.values[ds.complete.values]))
    monkeypatch.setattr(runner, "run_study", real)
    assert main(["study", str(d / "spec.toml"), "--out", str(store), "--resume"]) == 0
    _assert_same(store, ref)


def test_the_old_process_wide_stop_event_still_imports_and_warns():
    import threading

    with pytest.warns(DeprecationWarning, match="stop=threading.Event"):
        from jaxgear.study import STOP
    assert isinstance(STOP, threading.Event) and not STOP.is_set()


def test_resume_of_a_finished_store_says_so_and_writes_nothing(reference, capsys):
    d, ref, _ = reference
    before, around = _files(ref), sorted(os.listdir(d))
    capsys.readouterr()
    assert main(["study", str(d / "spec.toml"), "--out", str(ref), "--resume"]) == 0
    out, err = capsys.readouterr()
    assert err == "" and out.count("\n") == 1
    assert f"store {ref} is complete (7 of 7 designs)" in out and "nothing written" in out
    assert main(["study", str(d / "spec.toml"), "--out", str(ref), "--resume", "--json"]) == 0
    out, err = capsys.readouterr()
    assert err == "" and out.count("\n") == 1
    info = json.loads(out)
    assert info["complete"] and info["computed"] == 0 and info["done_before"] == 7
    assert _files(ref) == before and sorted(os.listdir(d)) == around


def test_resume_with_another_spec_is_refused_and_writes_nothing(reference, capsys):
    d, ref, _ = reference
    raw = _raw(analysis__rpm=FIG2_RPM, sampling__samples=7, sampling__seed=9, run={"batch": 2})
    (d / "other.toml").write_text(_toml(raw))
    before = _files(ref)
    capsys.readouterr()
    assert main(["study", str(d / "other.toml"), "--out", str(ref), "--resume"]) == 2
    err = capsys.readouterr().err
    assert "another spec" in err and "[sampling] seed" in err and err.count("\n") == 1
    assert _files(ref) == before


def test_a_bad_spec_fails_before_any_work_and_writes_nothing(tmp_path, capsys):
    (tmp_path / "bad.toml").write_text(_toml(_raw(vary={"I1": {"dist": "normal", "mean": 0.0125, "std": 0.001}})))
    assert main(["study", str(tmp_path / "bad.toml"), "--out", str(tmp_path / "s.zarr")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("jaxgear study: error: ") and "I1" in err and err.count("\n") == 1
    assert sorted(os.listdir(tmp_path)) == ["bad.toml"]


def test_the_store_reads_without_jaxgear(reference):
    _, ref, _ = reference
    code = ("import sys, xarray as xr; ds = xr.open_zarr(sys.argv[1]); "
            "assert 'jaxgear' not in sys.modules; "
            "print(ds.sizes['design'], ds.sizes['rpm'], ds.rms.dims, float(ds.I1.min()) > 0)")
    out = subprocess.run([sys.executable, "-c", code, str(ref)], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["7", "27", "('design',", "'branch',", "'rpm',", "'coordinate')", "True"]


# ---- Dask ----------------------------------------------------------------------------
def test_the_study_on_dask_local_2_gives_the_local_values(reference):
    import distributed  # noqa: F401  (the test extras: a missing one is an error)

    d, ref, _ = reference
    dask = run_study(jg.read_study_spec(d / "spec.toml"), d / "dask.zarr", dask="local:2")
    assert dask.complete and dask.batches == 4 and dask.executor.startswith("dask local:2")
    _assert_same(d / "dask.zarr", ref)


def test_the_report_command_writes_its_files_from_the_store(reference, tmp_path, capsys):
    d, ref, _ = reference
    capsys.readouterr()
    assert main(["study", "report", str(ref), "--out", str(tmp_path / "rep"), "--threshold", "10", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    names = sorted(os.path.basename(p) for p in info["files"])
    assert names == sorted(["report.json", "summary.csv", "bands.png", "histogram.png", "scatter.png",
                            "sensitivity.png"])
    rep = json.loads((tmp_path / "rep" / "report.json").read_text())
    ds = xr.open_zarr(ref).load()
    peak = ds.rms.isel(coordinate=0).max(dim=("branch", "rpm")).values
    assert rep["designs"]["complete"] == 7
    assert rep["exceedance"]["p"] == pytest.approx(np.mean(peak > 10e-6))
    assert main(["study", "report", str(tmp_path / "none.zarr"), "--out", str(tmp_path / "rep2")]) == 2
    err = capsys.readouterr().err
    assert "none.zarr" in err and err.count("\n") == 1 and not (tmp_path / "rep2").exists()

# ---- objectives, gradients and global sensitivity on the drivetrain ------------------------
def test_the_objective_and_its_gradient_per_design_match_the_single_design_gradient(tmp_path):
    from jaxgear.analysis.sensitivity import make_objective, value_and_gradient
    from jaxgear.study import report

    raw = _raw(vary={"I1": {"dist": "uniform", "tol": 0.1}, "ripple": {"dist": "uniform", "tol": 0.1}},
               sampling={"method": "lhs", "samples": 2, "seed": 1}, run={"batch": 2},
               analysis={"kind": "sweep", "rpm": FIG2_RPM, "ze": 12, "ripple": 0.3, "direction": "both",
                         "objective": {"kind": "band-rms"}})
    spec = parse_spec(raw)
    run_study(spec, tmp_path / "g.zarr")
    ds = jg.open_study(tmp_path / "g.zarr").load()
    obj = make_objective("band-rms", spec.base, rpm=spec.rpm)
    i = 1                                                               # the second lane of the batch
    system = apply_overrides(spec.base, [f"{n}={float(x)!r}" for n, x in zip(spec.names, ds["values"].values[i])])
    value, grad = value_and_gradient(obj, system, spec.names)
    assert float(ds.objective[i]) == pytest.approx(value, rel=1e-10)
    np.testing.assert_allclose(ds.gradient.values[i], [grad[n] for n in spec.names], rtol=1e-8)
    measures = report.dgsm(ds)
    assert set(measures) == {"I1", "ripple"}
    assert all(m["nu"] > 0 and m["bound"] > 0 for m in measures.values())


def test_sobol_indices_of_the_drivetrain_match_a_brute_force_estimate(tmp_path):
    """The band maximum of the mesh-1 rms over ripple (+-30%) and I1 (+-10%): the Saltelli
    estimate of the largest first-order index against Var(E[Y | x]) / Var(Y) on a full grid
    of the two uniform parameters (midpoints of 8 equal strata each, 64 designs)."""
    from jaxgear.study import report

    analysis = {"kind": "sweep", "rpm": "6000,6500,7000", "ze": 12, "ripple": 0.3, "direction": "up"}
    vary = {"ripple": {"dist": "uniform", "tol": 0.3}, "I1": {"dist": "uniform", "tol": 0.1}}
    sob = parse_spec(_raw(vary=vary, analysis=analysis, sampling={"method": "sobol", "samples": 256, "seed": 5},
                          run={"batch": 32}))
    run_study(sob, tmp_path / "sobol.zarr")
    ds = jg.open_study(tmp_path / "sobol.zarr").load()
    y = report.summaries(ds).band_max.values
    idx = report.sobol_indices(ds, y)

    levels = {}
    for name in ("ripple", "I1"):
        v = sob.variables[sob.names.index(name)].args
        levels[name] = v["low"] + (v["high"] - v["low"]) * (np.arange(8) + 0.5) / 8
    grid = parse_spec(_raw(vary={n: {"levels": levels[n].tolist()} for n in ("ripple", "I1")}, analysis=analysis,
                           sampling={"method": "grid", "samples": 1}, run={"batch": 32}))
    run_study(grid, tmp_path / "grid.zarr")
    g = jg.open_study(tmp_path / "grid.zarr").load()
    yg = report.summaries(g).band_max.values.reshape(8, 8)            # (ripple, I1)
    brute = {"ripple": np.var(yg.mean(axis=1)) / np.var(yg), "I1": np.var(yg.mean(axis=0)) / np.var(yg)}
    largest = max(brute, key=brute.get)
    assert largest == max(idx, key=lambda n: idx[n]["S1"]) == "ripple"
    assert idx[largest]["S1_conf"] < 0.2
    assert idx[largest]["S1"] == pytest.approx(brute[largest], abs=max(0.05, idx[largest]["S1_conf"]))
    assert idx[largest]["ST"] >= brute[largest] - max(0.05, idx[largest]["ST_conf"])
    assert idx["I1"]["S1"] == pytest.approx(brute["I1"], abs=max(0.05, idx["I1"]["S1_conf"]))


def test_a_study_of_a_graph_example_with_a_compliant_shaft_matches_its_sweeps(tmp_path):
    """Any gear train of the graph model: the compliant-countershaft example, its shaft
    stiffness lognormal and g1's inertia uniform; the store's coordinates name the shaft."""
    from jaxgear.config import parse_config
    from jaxgear.examples import example_toml

    raw = _raw(base={"example": "compliant-countershaft", "set": ["ripple=0.2"]},
               vary={"shaft.countershaft.stiffness": {"dist": "lognormal", "sigma": 0.2},
                     "body.g1.inertia": {"dist": "uniform", "tol": 0.1}},
               sampling={"method": "mc", "samples": 3, "seed": 2}, run={"batch": 3},
               analysis={"kind": "sweep", "rpm": "6000,6500,7000", "ze": 12, "direction": "up"})
    spec = parse_spec(raw)
    run_study(spec, tmp_path / "g.zarr")
    ds = jg.open_study(tmp_path / "g.zarr").load()
    assert list(ds.coordinate.values) == ["m1", "m2", "countershaft"] and list(ds.branch.values) == ["up"]
    base = apply_overrides(parse_config(example_toml("compliant-countershaft")), ["ripple=0.2", "ze=12.0"])
    windows = study_windows(spec, ds["values"].values)
    for i in range(3):
        system = apply_overrides(base, [f"{n}={float(x)!r}" for n, x in zip(spec.names, ds["values"].values[i])])
        ref = jg.sweep_continuation(system, spec.make_model(), spec.rpm, direction="up", windows=windows)
        np.testing.assert_allclose(ds.rms.values[i, 0], ref["up"].rms, rtol=1e-12, atol=0)


def test_the_folds_and_jumps_of_each_design_are_those_of_its_own_continuation(tmp_path):
    """``[analysis] folds`` on Fig. 2's case (ripple 0.3, Ze 12, 5900-7200 rpm): the base
    design (I1 at its paper value) has the folds of the ripple-only S-curve that the orbit
    solver found (5965.6 and 7114.0 rpm, tests/test_orbits.py); a design with I1 + 10 % has
    those of its own branch, traced here directly; the report counts the fold pairs in the
    band. The sweeps of both designs jump (the up and down sweeps coexist apart between the
    folds, and mesh 1 separates on the upper branch): the report flags them, the up sweep's
    jump within two speed steps of the upper fold, the down sweep's of the lower one."""
    from jaxgear.study import report

    raw = _raw(vary={"I1": {"levels": [0.012, 0.0132]}, "ripple": {"levels": [0.3]}},
               sampling={"method": "grid", "samples": 1}, run={"batch": 2},
               analysis={"kind": "sweep", "rpm": FIG2_RPM, "ze": 12, "ripple": 0.3, "direction": "both",
                         "folds": True})
    spec = parse_spec(raw)
    assert spec.variables[0].base == 0.012
    run_study(spec, tmp_path / "f.zarr")
    ds = jg.open_study(tmp_path / "f.zarr").load()
    assert ds.fold_count.values.tolist() == [2, 2]
    np.testing.assert_allclose(ds.fold_rpm.values[0, :2], [5965.6, 7114.0], atol=0.5)
    system = jg.excitation_only(apply_overrides(spec.base, ["I1=0.0132", "ripple=0.3"]), "ripple")
    problem = jg.shooting(system, spec.make_model())
    branch = jg.continue_orbits(problem, 5900.0, 7200.0, orbit=jg.periodic_orbit(problem, 5900.0, march=60),
                                on_stall="end", stall_points=30)
    np.testing.assert_allclose(ds.fold_rpm.values[1, :2], sorted(f.value for f in branch.folds()), rtol=1e-9)
    assert ds.fold_rpm.values[1, 0] > ds.fold_rpm.values[0, 0]            # more inertia: the lower fold moves up
    rep = report.report(ds)
    assert rep["folds"]["fold_pair_in_band"]["count"] == 2 and rep["folds"]["failed"] == 0
    # the jumps: real ones, where the folds are
    s = report.summaries(ds)
    assert s.jump.values.tolist() == [True, True] and s.hysteresis.values.tolist() == [True, True]
    assert rep["jump"]["count"] == 2
    np.testing.assert_allclose(s.jump_rpm.sel(branch="up").values, ds.fold_rpm.values[:, 1], atol=100.0)
    np.testing.assert_allclose(s.jump_rpm.sel(branch="down").values, ds.fold_rpm.values[:, 0], atol=100.0)


def test_a_linear_study_with_steep_flanks_has_no_jump(tmp_path):
    """Low ripple (0.02): no tooth separates anywhere and the up and down sweeps agree, so
    the response is linear, but its flank near 5850 rpm rises by more than 25 % per 100 rpm
    step on every design (the step rule alone flagged a jump on each): no jump."""
    from jaxgear.study import report

    raw = _raw(vary={"I1": {"levels": [0.012, 0.0132]}, "ripple": {"levels": [0.02]}},
               sampling={"method": "grid", "samples": 1}, run={"batch": 2},
               analysis={"kind": "sweep", "rpm": LINEAR_RPM, "ze": 12, "ripple": 0.02, "direction": "both"})
    run_study(parse_spec(raw), tmp_path / "lin.zarr")
    ds = jg.open_study(tmp_path / "lin.zarr").load()
    assert np.all(ds.motion.values == 0) and np.all(ds.separated_fraction.values == 0)   # NI everywhere
    rms = ds.rms.isel(coordinate=0).values                                              # (design, branch, rpm)
    np.testing.assert_allclose(rms[:, 0], rms[:, 1], rtol=0.01)                        # one branch
    rise = np.abs(np.diff(rms, axis=2)) / np.maximum(rms[..., 1:], rms[..., :-1])
    assert np.all(rise.max(axis=2) > 0.3)                                               # steep, every design
    s = report.summaries(ds)
    assert not s.jump.values.any() and not s.hysteresis.values.any()
    assert np.isnan(s.jump_rpm.values).all()
    assert report.report(ds)["jump"] == {"p": 0.0, "standard_error": 0.0, "count": 0}


def test_ishigami_indices_through_the_study_path(tmp_path):
    """The Ishigami function (a = 7, b = 0.1) of three parameters uniform on [-pi, pi]
    (three phases of train A, so a real spec), through the study's own path: the spec,
    its Saltelli designs, the store (created, written batch by batch, reopened) and the
    report's Sobol indices; against the closed form (S1 = 0.314, 0.442, 0; ST = 0.558,
    0.442, 0.244)."""
    from jaxgear.study import report

    names = ["ripple_phase", "mesh.m1.phi.1", "mesh.m1.psi.1"]
    spec = parse_spec(_raw(vary={n: {"dist": "uniform", "low": -np.pi, "high": np.pi} for n in names},
                           sampling={"method": "sobol", "samples": 1024, "seed": 11}, run={"batch": 1024},
                           analysis={"kind": "sweep", "rpm": "6000", "direction": "up",
                                     "objective": {"kind": "band-rms"}}))
    values = sample_designs(spec)
    assert values.shape == (1024 * 5, 3)
    x1, x2, x3 = values.T
    y = np.sin(x1) + 7.0 * np.sin(x2) ** 2 + 0.1 * x3 ** 4 * np.sin(x1)
    path = tmp_path / "ishigami.zarr"
    st.create(path, st.template(spec, values, ["m1", "m2"], ["m1", "m2"], {"sampling": json.dumps(
        {"method": "sobol", "samples": 1024, "seed": 11, "calc_second_order": False})}), spec.batch)
    for k in range(5):
        rows = slice(1024 * k, 1024 * (k + 1))
        metrics = {n: np.zeros((1024, 1, 1, 2), st.METRICS[n][4]) for n in st.METRICS}
        st.write_batch(path, 1024 * k, metrics, y[rows], np.zeros((1024, 3)))
    ds = jg.open_study(path).load()
    idx = report.sobol_indices(ds, ds.objective.values)
    s1, stot = (0.3139, 0.4424, 0.0), (0.5576, 0.4424, 0.2437)
    for n, a, b in zip(names, s1, stot):
        assert idx[n]["S1"] == pytest.approx(a, abs=0.05) and idx[n]["ST"] == pytest.approx(b, abs=0.05)
