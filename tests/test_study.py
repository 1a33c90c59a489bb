"""Design studies (jaxgear.study): the spec's checks, the seeded designs, the batched sweep
against the sweep it batches, the store's resume after SIGKILL and Ctrl-C, Dask against
the local executor, and Sobol indices of the drivetrain against a brute-force estimate.

Reduced sizes: a few speeds per sweep (benchmarks/study_throughput.py runs the full ones).
"""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

xr = pytest.importorskip("xarray")
pytest.importorskip("zarr")
pytest.importorskip("SALib")

import jaxgear as jg  # noqa: E402
from jaxgear import ParameterError  # noqa: E402
from jaxgear.config import apply_overrides  # noqa: E402
from jaxgear.study import store as st  # noqa: E402
from jaxgear.study.batch import design_train, sweep_batch  # noqa: E402
from jaxgear.study.runner import run_study, study_windows  # noqa: E402
from jaxgear.study.sampling import sample_designs  # noqa: E402
from jaxgear.study.spec import parse_spec  # noqa: E402
from jaxgear.model.paths import get_value  # noqa: E402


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


# ---- the batched sweep -------------------------------------------------------------
def test_a_batch_gives_what_the_sweep_gives_for_each_design():
    spec = parse_spec(_raw())
    values = sample_designs(spec)[:3]
    windows = study_windows(spec, sample_designs(spec))
    out = sweep_batch(spec.base, spec.make_model(), spec.names, values, spec.rpm, windows)
    for i in (0, 2):
        system = apply_overrides(spec.base, [f"I1={float(values[i, 0])!r}", f"ripple={float(values[i, 1])!r}"])
        ref = jg.sweep_continuation(system, spec.make_model(), spec.rpm, windows=windows)
        for k, lab in enumerate(("up", "down")):
            np.testing.assert_allclose(out["rms"][i, k], ref[lab].rms, rtol=1e-12, atol=0)
            np.testing.assert_allclose(out["max_force_ratio"][i, k], ref[lab].max_force_ratio, rtol=1e-12)
            np.testing.assert_array_equal(out["motion"][i, k], ref[lab].motion)


# ---- the store and resume ----------------------------------------------------------
# what the console script runs, with Python's SIGINT handler even where the test runner was
# started with SIGINT ignored (a background job: its children inherit the ignored SIGINT)
CONSOLE = ("import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler);"
           " from jaxgear.cli import main; sys.exit(main())")


def _study_cli(spec_path, store, *extra, **kw):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen([sys.executable, "-c", CONSOLE, "study", str(spec_path), "--out", str(store),
                             *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, **kw)


def _assert_same(a, b, rtol=1e-12):
    a, b = xr.open_zarr(a), xr.open_zarr(b)
    assert bool(a.complete.all()) and bool(b.complete.all())
    for v in ("rms", "p2p", "max_force_ratio", "separated_fraction", "force_rms", "values"):
        np.testing.assert_allclose(a[v].values, b[v].values, rtol=rtol, atol=0, err_msg=v)
    np.testing.assert_array_equal(a.motion.values, b.motion.values)
    assert a.attrs["spec_fingerprint"] == b.attrs["spec_fingerprint"]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted run of a 24-design, 6-batch study, and its spec file."""
    d = tmp_path_factory.mktemp("study")
    raw = _raw(analysis__rpm="6000:7000:50", sampling__samples=24)
    (d / "spec.toml").write_text(_toml(raw))
    run = run_study(jg.read_study_spec(d / "spec.toml"), d / "ref.zarr")
    assert run.complete and run.computed == 24 and run.batches == 6
    return d, d / "ref.zarr"


def _wait_for_batches(store, n_designs, batch, count, proc, timeout=240):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if (store / "complete" / ".zarray").exists():
            done = st.completed_batches(store, n_designs, batch)
            if done.sum() >= count:
                return done
        if proc.poll() is not None:
            raise AssertionError(f"the study ended early: {proc.communicate()}")
        time.sleep(0.02)
    raise AssertionError("no batch completed in time")


def test_sigkill_mid_batch_then_resume_equals_an_uninterrupted_run(reference):
    d, ref = reference
    store = d / "killed.zarr"
    proc = _study_cli(d / "spec.toml", store, "--jobs", "1")   # one batch at a time: ~1 s to kill in
    _wait_for_batches(store, 24, 4, 1, proc)
    proc.send_signal(signal.SIGKILL)                   # in the middle of the next batches
    proc.wait()
    done = st.completed_batches(store, 24, 4)
    assert 1 <= done.sum() < 6
    ds = xr.open_zarr(store)
    # every design of an unfinished batch is marked so (its rows NaN, or the values of a
    # batch killed between its rows and its flags: either way not complete)
    assert int((~ds.complete.values).sum()) == 24 - 4 * int(done.sum())
    assert np.all(np.isfinite(ds.rms.values[ds.complete.values]))
    # a batch left half-written: rows of a missing batch filled, its flags not set
    k = int(np.flatnonzero(~done)[0])
    half = {name: np.full(ds[name].isel(design=slice(0, 4)).shape, 7, st.METRICS[name][4]) for name in st.METRICS}
    xr.Dataset({n: (("design", "branch", "rpm", st.METRICS[n][0]), v) for n, v in half.items()}).to_zarr(
        store, region={"design": slice(4 * k, 4 * k + 4)})
    res = _study_cli(d / "spec.toml", store, "--resume", "--json")
    out, err = res.communicate(timeout=600)
    assert res.returncode == 0, err
    info = json.loads(out)
    assert info["done_before"] == 4 * int(done.sum()) and info["computed"] == 24 - info["done_before"]
    _assert_same(store, ref)


def test_ctrl_c_stops_after_the_running_batch_and_resume_finishes(reference):
    d, ref = reference
    store = d / "interrupted.zarr"
    proc = _study_cli(d / "spec.toml", store, "--jobs", "2")
    # Ctrl-C once the store is in place, while the first two batches (one per thread)
    # compile and run: a post-compile batch takes ~0.1 s, so a Ctrl-C timed after a batch
    # completed would race the next ones; this one has seconds to spare
    t0 = time.time()
    while not (store / "complete" / ".zarray").exists():
        assert proc.poll() is None, proc.communicate()
        assert time.time() - t0 < 240, "the store was not created in time"
        time.sleep(0.02)
    assert not st.completed_batches(store, 24, 4).any()
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err
    assert "stopping after the running batch" in err and "--resume" in out
    done = st.completed_batches(store, 24, 4)
    # the batches running at the Ctrl-C (one per thread) were finished and kept, no new one began
    assert done.sum() == 2, done
    ds = xr.open_zarr(store)
    assert int(ds.complete.values.sum()) == 8
    assert np.all(np.isfinite(ds.rms.values[ds.complete.values]))
    res = _study_cli(d / "spec.toml", store, "--resume")
    res.communicate(timeout=600)
    assert res.returncode == 0
    _assert_same(store, ref)


def test_resume_with_another_spec_is_refused_and_writes_nothing(reference):
    d, ref = reference
    raw = _raw(analysis__rpm="6000:7000:50", sampling__seed=9)
    (d / "other.toml").write_text(_toml(raw))
    before = sorted(p.stat().st_mtime_ns for p in ref.rglob("*") if p.is_file())
    res = _study_cli(d / "other.toml", ref, "--resume")
    _, err = res.communicate(timeout=300)
    assert res.returncode == 2
    assert "another spec" in err and "[sampling] seed" in err
    assert sorted(p.stat().st_mtime_ns for p in ref.rglob("*") if p.is_file()) == before


def test_a_bad_spec_fails_before_any_work_and_writes_nothing(tmp_path):
    (tmp_path / "bad.toml").write_text(_toml(_raw(vary={"I1": {"dist": "normal", "mean": 0.0125, "std": 0.001}})))
    res = _study_cli(tmp_path / "bad.toml", tmp_path / "s.zarr")
    _, err = res.communicate(timeout=300)
    assert res.returncode == 2 and "I1" in err
    assert not (tmp_path / "s.zarr").exists() and sorted(os.listdir(tmp_path)) == ["bad.toml"]


def test_the_store_reads_without_jaxgear(reference):
    _, ref = reference
    code = ("import sys, xarray as xr; ds = xr.open_zarr(sys.argv[1]); "
            "assert 'jaxgear' not in sys.modules; "
            "print(ds.sizes['design'], ds.sizes['rpm'], ds.rms.dims, float(ds.I1.min()) > 0)")
    out = subprocess.run([sys.executable, "-c", code, str(ref)], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["24", "21", "('design',", "'branch',", "'rpm',", "'coordinate')", "True"]


# ---- Dask ----------------------------------------------------------------------------
def test_a_64_design_study_on_dask_local_2_gives_the_local_values(tmp_path):
    pytest.importorskip("distributed")
    raw = _raw(sampling={"method": "mc", "samples": 64, "seed": 7}, run={"batch": 16},
               analysis={"kind": "sweep", "rpm": "6000,6500,7000", "ze": 12, "direction": "both"})
    (tmp_path / "spec.toml").write_text(_toml(raw))
    local = run_study(jg.read_study_spec(tmp_path / "spec.toml"), tmp_path / "local.zarr")
    dask = run_study(jg.read_study_spec(tmp_path / "spec.toml"), tmp_path / "dask.zarr", dask="local:2")
    assert local.complete and dask.complete and dask.executor.startswith("dask local:2")
    _assert_same(tmp_path / "dask.zarr", tmp_path / "local.zarr")


def test_the_report_command_writes_its_files_from_the_store(reference, tmp_path):
    d, ref = reference
    res = subprocess.run([sys.executable, "-m", "jaxgear.cli.app", "study", "report", str(ref), "--out",
                          str(tmp_path / "rep"), "--threshold", "10", "--json"], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    info = json.loads(res.stdout)
    names = sorted(os.path.basename(p) for p in info["files"])
    assert names == sorted(["report.json", "summary.csv", "bands.png", "histogram.png", "scatter.png",
                            "sensitivity.png"])
    rep = json.loads((tmp_path / "rep" / "report.json").read_text())
    ds = xr.open_zarr(ref).load()
    peak = ds.rms.isel(coordinate=0).max(dim=("branch", "rpm")).values
    assert rep["designs"]["complete"] == 24
    assert rep["exceedance"]["p"] == pytest.approx(np.mean(peak > 10e-6))
    bad = subprocess.run([sys.executable, "-m", "jaxgear.cli.app", "study", "report", str(tmp_path / "none.zarr"),
                          "--out", str(tmp_path / "rep2")], capture_output=True, text=True)
    assert bad.returncode == 2 and "none.zarr" in bad.stderr and not (tmp_path / "rep2").exists()


# ---- objectives, gradients and global sensitivity on the drivetrain ------------------------
def test_the_objective_and_its_gradient_per_design_match_the_single_design_gradient(tmp_path):
    from jaxgear.analysis.sensitivity import make_objective, value_and_gradient
    from jaxgear.study import report

    raw = _raw(vary={"I1": {"dist": "uniform", "tol": 0.1}, "ripple": {"dist": "uniform", "tol": 0.1}},
               sampling={"method": "lhs", "samples": 4, "seed": 1},
               analysis={"kind": "sweep", "rpm": "6000:7000:500", "ze": 12, "ripple": 0.3, "direction": "up",
                         "objective": {"kind": "band-rms"}})
    spec = parse_spec(raw)
    run_study(spec, tmp_path / "g.zarr")
    ds = jg.open_study(tmp_path / "g.zarr").load()
    obj = make_objective("band-rms", spec.base, rpm=spec.rpm)
    i = 2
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


def test_the_folds_of_each_design_are_those_of_its_own_continuation(tmp_path):
    """``[analysis] folds``: the base design (I1 at its paper value) has the folds of the
    Fig. 2 ripple-only S-curve that the orbit solver found (5965.6 and 7114.0 rpm,
    tests/test_orbits.py); a design with I1 + 10 % has those of its own branch, traced
    here directly; the report counts the fold pairs in the band."""
    from jaxgear.study import report

    raw = _raw(vary={"I1": {"levels": [0.012, 0.0132]}}, sampling={"method": "grid", "samples": 1},
               run={"batch": 2},
               analysis={"kind": "sweep", "rpm": "5000:8500:500", "ze": 12, "ripple": 0.3, "direction": "up",
                         "folds": True})
    spec = parse_spec(raw)
    assert spec.variables[0].base == 0.012
    run_study(spec, tmp_path / "f.zarr")
    ds = jg.open_study(tmp_path / "f.zarr").load()
    assert ds.fold_count.values.tolist() == [2, 2]
    np.testing.assert_allclose(ds.fold_rpm.values[0, :2], [5965.6, 7114.0], atol=0.5)
    system = jg.excitation_only(apply_overrides(spec.base, ["I1=0.0132"]), "ripple")
    problem = jg.shooting(system, spec.make_model())
    branch = jg.continue_orbits(problem, 5000.0, 8500.0, orbit=jg.periodic_orbit(problem, 5000.0, march=60),
                                on_stall="end", stall_points=30)
    np.testing.assert_allclose(ds.fold_rpm.values[1, :2], sorted(f.value for f in branch.folds()), rtol=1e-9)
    assert ds.fold_rpm.values[1, 0] > ds.fold_rpm.values[0, 0]            # more inertia: the lower fold moves up
    folds = report.report(ds)["folds"]
    assert folds["fold_pair_in_band"]["count"] == 2 and folds["failed"] == 0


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
