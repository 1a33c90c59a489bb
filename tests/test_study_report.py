"""The design-study report (jaxgear.study.report) against independent results.

Synthetic study Datasets only (no simulation): the Ishigami function's analytic Sobol
indices, the DGSM of a linear function, hand-made jumps and hysteresis in the sweeps,
binomial exceedance estimates, and the files of write_report (also from a Zarr store).
"""

import json
import math

import numpy as np
import pytest
import xarray as xr

from jaxgear._errors import ParameterError
from jaxgear.study import report as rp

RPM = np.arange(1000.0, 5001.0, 100.0)          # 41 speeds, rev/min


def study(values, names, *, rms=None, method="mc", samples=None, seed=1, complete=None, objective=None,
          gradient=None, parameters=None, band=None, branches=("up", "down"), title="synthetic train",
          motion=None):
    """A Dataset with the study schema: ``values`` (N, P) in SI units; ``rms`` (N, B, S, C);
    ``motion`` (N, B, S, 2), default NI below 3000 rpm and SSI on mesh 1 from there."""
    values = np.asarray(values, float)
    n, p = values.shape
    b, s = len(branches), RPM.size
    coords = ["m1", "m2", "shaft"]
    meshes = ["m1", "m2"]
    if rms is None:
        rms = np.broadcast_to(1e-6 * (1 + 0.2 * np.sin(RPM / 700.0))[None, None, :, None], (n, b, s, 3)).copy()
    rng = np.random.default_rng(seed)
    ratio = 1.5 + rng.random((n, b, s, 2))
    if motion is None:
        motion = np.zeros((n, b, s, 2), np.int8)
        motion[:, :, 20:, 0] = 1
    motion = np.asarray(motion, np.int8)
    complete = np.ones(n, bool) if complete is None else np.asarray(complete, bool)
    rms = np.asarray(rms, float).copy()
    rms[~complete] = np.nan
    ratio[~complete] = np.nan
    data = {
        "rms": (("design", "branch", "rpm", "coordinate"), rms),
        "p2p": (("design", "branch", "rpm", "coordinate"), 2.8 * rms),
        "max_force_ratio": (("design", "branch", "rpm", "mesh"), ratio),
        "separated_fraction": (("design", "branch", "rpm", "mesh"), np.zeros((n, b, s, 2))),
        "motion": (("design", "branch", "rpm", "mesh"), motion),
        "force_rms": (("design", "branch", "rpm", "mesh"), np.full((n, b, s, 2), 100.0)),
        "values": (("design", "param"), values),
        "complete": ("design", complete),
    }
    if objective is not None:
        data["objective"] = ("design", np.asarray(objective, float))
    if gradient is not None:
        data["gradient"] = (("design", "param"), np.asarray(gradient, float))
    if parameters is None:
        parameters = [{"name": nm, "unit": "", "dist": "uniform", "low": float(values[:, i].min()),
                       "high": float(values[:, i].max())} for i, nm in enumerate(names)]
    attrs = {"sampling": json.dumps({"method": method, "samples": samples or n, "seed": seed,
                                     "calc_second_order": False}),
             "parameters": json.dumps(parameters), "title": title}
    if band is not None:
        attrs["band"] = json.dumps(list(band))
    ds = xr.Dataset(data, coords={"design": np.arange(n), "branch": list(branches), "rpm": RPM,
                                  "coordinate": coords, "mesh": meshes, "param": list(names)}, attrs=attrs)
    for i, nm in enumerate(names):                     # the 1-D copies the store also holds
        ds = ds.assign_coords({nm: ("design", values[:, i])})
    return ds


def step(lo_value, hi_value, at_rpm):
    """rms that is ``lo_value`` below ``at_rpm`` and ``hi_value`` above (m)."""
    return np.where(RPM < at_rpm, lo_value, hi_value)


def jump_study(**kw):
    """Design 0 smooth (separation from 3000 rpm on, no step); 1: up jumps down at 3050,
    down jumps up at 2550 (hysteresis in 2600-3000), separating from 3000 rpm on; 2: a jump
    at 4550 only (both branches), where mesh 1 starts to separate; 3: incomplete."""
    n = 4
    rms = np.empty((n, 2, RPM.size, 3))
    smooth = 1e-6 * (1 + 0.1 * np.sin(RPM / 900.0))
    rms[:] = smooth[None, None, :, None]
    rms[1, 0, :, 0] = step(3e-6, 1e-6, 3050.0)       # up: on the upper branch until 3000, falls after
    rms[1, 1, :, 0] = step(3e-6, 1e-6, 2550.0)       # down: jumps up below 2600
    rms[2, :, :, 0] = step(1e-6, 2e-6, 4550.0)
    motion = np.zeros((n, 2, RPM.size, 2), np.int8)
    motion[:, :, 20:, 0] = 1                         # SSI on mesh 1 from 3000 rpm
    motion[2, :, :, 0] = step(0, 1, 4550.0)          # design 2: SSI only from 4600 rpm
    values = np.arange(n * 2, dtype=float).reshape(n, 2) + 1.0
    return study(values, ["I1", "ripple"], rms=rms, complete=[True, True, True, False], motion=motion, **kw)


# ---- summaries ----------------------------------------------------------------------------

def test_summaries_jump_and_hysteresis():
    s = rp.summaries(jump_study())
    assert list(s.design.values) == [0, 1, 2]                 # the incomplete design is dropped
    assert s.jump.values.tolist() == [False, True, True]
    assert s.hysteresis.values.tolist() == [False, True, False]
    assert s.jump_rpm.sel(design=1, branch="up") == pytest.approx(3050.0)
    assert s.jump_rpm.sel(design=1, branch="down") == pytest.approx(2550.0)
    assert np.isnan(s.jump_rpm.sel(design=0)).all()
    assert s.band_max.values[1] == pytest.approx(3e-6)
    assert s.band_max.values[0] == pytest.approx(1e-6 * (1 + 0.1 * np.sin(RPM / 900.0)).max())
    assert np.all((s.force_max.values >= 1.5) & (s.force_max.values <= 2.5))
    assert s.attrs["band"] == [1000.0, 5000.0]
    assert s.worst_motion.sel(mesh="m1").values.tolist() == [1, 1, 1]


def test_a_jump_is_a_change_of_branch_not_a_steep_flank():
    """A 50 % rise between two speeds is a jump only with a change of motion type at it or
    next to it, or where the up and down sweeps coexist apart: a steep flank of a linear
    response (no separation) or of a separated one (SSI throughout) is not."""
    rise = step(1e-6, 1.5e-6, 3050.0)                # a 33 % step between 3000 and 3100 rpm
    n = 5
    rms = np.broadcast_to(rise[None, None, :, None], (n, 1, RPM.size, 3)).copy()
    motion = np.zeros((n, 1, RPM.size, 2), np.int8)  # 0: NI everywhere (a linear flank)
    motion[1, 0, :, 1] = step(0, 1, 3050.0)          # 1: mesh 2 separates across the step
    motion[2, 0, :, 0] = step(0, 1, 2950.0)          # 2: separation starts one speed before it
    motion[3] = 1                                    # 3: SSI throughout: a flank of a separated response
    motion[4, 0, :, 0] = step(0, 1, 3350.0)          # 4: separation starts three speeds after it
    s = rp.summaries(study(np.ones((n, 1)), ["I1"], rms=rms, branches=("up",), motion=motion))
    assert s.jump.values.tolist() == [False, True, True, False, False]
    np.testing.assert_array_equal(s.jump_rpm.values[:, 0], [np.nan, 3050.0, 3050.0, np.nan, np.nan])
    # two branches that part: the step leaves a speed where the sweeps coexist apart
    both = np.empty((3, 2, RPM.size, 3))
    both[:] = rise[None, None, :, None]
    both[1, 1, :, 0] = step(1e-6, 1.5e-6, 2550.0)    # 1: down falls at 2550, up at 3050: apart in 2600-3000
    both[2, 0, :, 0] = step(1e-6, 1.2e-6, 3050.0)    # 2: up and down differ by 20 % < 25 % above 3000
    ds = study(np.ones((3, 1)), ["I1"], rms=both, motion=np.zeros((3, 2, RPM.size, 2), np.int8))
    s2 = rp.summaries(ds)
    assert s2.jump.values.tolist() == [False, True, False] and s2.hysteresis.values.tolist() == [False, True, False]
    np.testing.assert_array_equal(s2.jump_rpm.values[1], [3050.0, 2550.0])
    # a store without motion: coexistence only
    assert rp.summaries(ds.drop_vars("motion")).jump.values.tolist() == [False, True, False]
    assert not rp.summaries(study(np.ones((n, 1)), ["I1"], rms=rms, branches=("up",),
                                  motion=motion).drop_vars("motion")).jump.values.any()


def test_band_restriction_excludes_outside_jump():
    ds = jump_study()
    s = rp.summaries(ds, band=(1000.0, 4000.0))
    assert s.jump.values.tolist() == [False, True, False]
    assert s.band_max.values[2] == pytest.approx(1e-6)
    # the band from the store's attrs, and a band that holds only the upper branch of design 1
    s2 = rp.summaries(jump_study(band=(1000.0, 4000.0)))
    assert s2.jump.values.tolist() == [False, True, False]
    s3 = rp.summaries(ds, band=(3200.0, 5000.0))
    assert s3.jump.values.tolist() == [False, False, True] and not s3.hysteresis.values.any()
    # another coordinate: all smooth
    assert not rp.summaries(ds, coordinate="m2").jump.values.any()


def test_bad_band_and_options():
    ds = jump_study()
    with pytest.raises(ParameterError, match="lo < hi"):
        rp.summaries(ds, band=(3000.0, 2000.0))
    with pytest.raises(ParameterError, match="no speed"):
        rp.summaries(ds, band=(6000.0, 7000.0))
    with pytest.raises(ParameterError, match="coordinate"):
        rp.summaries(ds, coordinate="q9")
    with pytest.raises(ParameterError, match="jump_rtol"):
        rp.summaries(ds, jump_rtol=1.5)
    with pytest.raises(ParameterError, match="0 of 2"):
        rp.complete_designs(study(np.ones((2, 1)), ["I1"], complete=[False, False]))


def test_single_branch_has_no_hysteresis():
    n = 2
    rms = np.full((n, 1, RPM.size, 3), 1e-6)
    rms[1, 0, :, 0] = step(1e-6, 3e-6, 2050.0)
    motion = np.zeros((n, 1, RPM.size, 2), np.int8)
    motion[1, 0, :, 0] = step(0, 1, 2050.0)          # design 1 separates where it jumps
    s = rp.summaries(study(np.ones((n, 1)), ["I1"], rms=rms, branches=("up",), motion=motion))
    assert s.jump.values.tolist() == [False, True]
    assert not s.hysteresis.values.any()
    bands = rp.percentile_bands(study(np.ones((n, 1)), ["I1"], rms=rms, branches=("up",)))
    assert set(bands) == {"rpm", "up"}


def test_percentile_bands():
    n = 101
    rms = np.zeros((n, 2, RPM.size, 3))
    rms[:] = (np.arange(n) * 1e-8)[:, None, None, None]       # design i: rms = i * 10 nm
    b = rp.percentile_bands(study(np.ones((n, 1)), ["I1"], rms=rms), percentiles=(5, 50, 95))
    for br in ("up", "down"):
        np.testing.assert_allclose(b[br][5], 5e-8)
        np.testing.assert_allclose(b[br][50], 50e-8)
        np.testing.assert_allclose(b[br][95], 95e-8)
    np.testing.assert_array_equal(b["rpm"], RPM)


# ---- probabilities ------------------------------------------------------------------------

def test_exceedance_probability_known_data():
    v = np.arange(100.0)                                     # 0..99: 10 above 89.5
    p, se = rp.exceedance_probability(v, 89.5)
    assert p == pytest.approx(0.1)
    assert se == pytest.approx(math.sqrt(0.1 * 0.9 / 100))
    p, se = rp.exceedance_probability(np.r_[v, np.nan], 89.5)  # NaN left out
    assert p == pytest.approx(0.1)
    assert rp.exceedance_probability(v, 1000.0) == (0.0, 0.0)
    with pytest.raises(ParameterError):
        rp.exceedance_probability([np.nan], 1.0)
    pj, sej = rp.jump_probability(rp.summaries(jump_study()))
    assert pj == pytest.approx(2 / 3) and sej == pytest.approx(math.sqrt(2 / 9 / 3))


# ---- Sobol ----------------------------------------------------------------------------------

def ishigami_study(samples=1024, seed=7, complete=None):
    from SALib.sample import sobol as salib_sample

    problem = {"num_vars": 3, "names": ["x1", "x2", "x3"], "bounds": [[0.0, 1.0]] * 3}
    unit = salib_sample.sample(problem, samples, calc_second_order=False, seed=seed)
    x = -np.pi + 2 * np.pi * unit                             # U(-pi, pi): the inverse CDF
    a, b = 7.0, 0.1
    y = np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])
    params = [{"name": n, "unit": "", "dist": "uniform", "low": -np.pi, "high": np.pi} for n in problem["names"]]
    shape = 1e-6 * (1 + 0.2 * np.sin(RPM / 700.0))
    rms = np.broadcast_to(shape[None, None, :, None], (y.size, 2, RPM.size, 3)) * (1 + 0.05 * (y - y.min()))[
        :, None, None, None]                                   # band_max grows with Y
    ds = study(x, problem["names"], rms=rms, method="sobol", samples=samples, seed=seed, objective=y,
               parameters=params, complete=complete)
    return ds


def test_sobol_ishigami_analytic():
    ds = ishigami_study()
    assert ds.sizes["design"] == 1024 * 5
    res = rp.sobol_indices(ds, ds.objective.values)
    s1 = {"x1": 0.3139, "x2": 0.4424, "x3": 0.0}
    st = {"x1": 0.5576, "x2": 0.4424, "x3": 0.2437}
    for n in s1:
        assert res[n]["S1"] == pytest.approx(s1[n], abs=0.05)
        assert res[n]["ST"] == pytest.approx(st[n], abs=0.05)
        assert 0 < res[n]["ST_conf"] < 0.1
    top = rp.influential(ds, ds.objective.values, k=2)
    assert top["method"] == "sobol ST" and top["names"] == ["x1", "x2"]


def test_sobol_refuses_lhs_and_incomplete():
    ds = ishigami_study(samples=64)
    lhs = ds.assign_attrs(sampling=json.dumps({"method": "lhs", "samples": 320, "seed": 1}))
    with pytest.raises(ParameterError, match="method 'sobol'"):
        rp.sobol_indices(lhs, lhs.objective.values)
    done = np.ones(ds.sizes["design"], bool)
    done[5] = False
    part = ishigami_study(samples=64, complete=done)
    with pytest.raises(ParameterError, match="full Saltelli sample"):
        rp.sobol_indices(part, part.objective.values)
    with pytest.raises(ParameterError, match="values"):
        rp.sobol_indices(ds, ds.objective.values[:-1])
    # an LHS study ranks by |rank correlation| instead
    top = rp.influential(lhs, lhs.objective.values, k=3)
    assert top["method"] == "|spearman rho|" and len(top["names"]) == 3


# ---- DGSM -----------------------------------------------------------------------------------

def test_dgsm_linear_function():
    rng = np.random.default_rng(3)
    n = 20000
    lows, highs = np.array([0.0, -2.0, 10.0]), np.array([1.0, 2.0, 10.5])
    c = np.array([3.0, -1.0, 8.0])
    x = lows + (highs - lows) * rng.random((n, 3))
    y = x @ c
    names = ["a", "b", "c"]
    params = [{"name": nm, "unit": "m", "dist": "uniform", "low": lo, "high": hi}
              for nm, lo, hi in zip(names, lows, highs)]
    ds = study(x, names, objective=y, gradient=np.broadcast_to(c, (n, 3)), parameters=params)
    d = rp.dgsm(ds)
    var_y = np.sum(c ** 2 * (highs - lows) ** 2 / 12)         # analytic Var(Y)
    for i, nm in enumerate(names):
        assert d[nm]["nu"] == c[i] ** 2                        # exact: the gradient is constant
        expected = (highs[i] - lows[i]) ** 2 * c[i] ** 2 / (math.pi ** 2 * var_y)
        assert d[nm]["bound"] == pytest.approx(expected, rel=0.03)
        # exactly, with the sample variance the function uses
        assert d[nm]["bound"] == pytest.approx(
            (highs[i] - lows[i]) ** 2 * c[i] ** 2 / (math.pi ** 2 * np.var(y, ddof=1)), rel=1e-12)
        st = c[i] ** 2 * (highs[i] - lows[i]) ** 2 / 12 / var_y  # exact ST of a linear function
        assert d[nm]["bound"] >= st
    # normal parameters: the constant is std^2 (then the bound equals ST for a linear Y)
    xn = rng.normal(0.0, [1.0, 2.0, 0.5], (n, 3))
    yn = xn @ c
    pn = [{"name": nm, "unit": "", "dist": "normal", "mean": 0.0, "std": s} for nm, s in zip(names, [1.0, 2.0, 0.5])]
    dn = rp.dgsm(study(xn, names, objective=yn, gradient=np.broadcast_to(c, (n, 3)), parameters=pn))
    var_n = np.sum(c ** 2 * np.array([1.0, 4.0, 0.25]))
    for i, nm in enumerate(names):
        assert dn[nm]["bound"] == pytest.approx(c[i] ** 2 * [1.0, 4.0, 0.25][i] / var_n, rel=0.03)
    with pytest.raises(ParameterError, match="gradient"):
        rp.dgsm(study(x, names, objective=y))


# ---- report and files -----------------------------------------------------------------------

def test_report_numbers_are_json():
    ds = jump_study()
    rep = rp.report(ds, threshold=2.5e-6)
    text = json.dumps(rep, allow_nan=False)
    back = json.loads(text)
    assert back["designs"] == {"complete": 3, "total": 4}
    assert back["band_rpm"] == [1000.0, 5000.0]
    assert back["exceedance"]["p"] == pytest.approx(1 / 3)
    assert back["jump"]["p"] == pytest.approx(2 / 3)
    assert back["band_max_um"]["50"] == pytest.approx(back["band_max"]["50"] * 1e6)
    assert "skipped" in back["sobol"] and back["dgsm"] is None
    assert set(back["rank_correlation"]) == {"I1", "ripple"}
    assert rp.report(ds)["exceedance"] is None


def test_write_report_files(tmp_path):
    ds = ishigami_study(samples=64)
    names = ["x1", "x2", "x3"]
    ds["gradient"] = (("design", "param"), np.ones((ds.sizes["design"], 3)))
    out = tmp_path / "rep"
    paths = rp.write_report(ds, out, threshold=1.1e-6)
    assert sorted(p.split("/")[-1] for p in paths) == sorted(rp.REPORT_FILES)
    rep = json.loads((out / "report.json").read_text())
    assert set(rep["sobol"]["indices"]) == set(names)
    assert set(rep["dgsm"]["measures"]) == set(names)
    lines = (out / "summary.csv").read_text().splitlines()
    assert lines[0] == "design,x1,x2,x3,band_max_um,force_max,jump"
    assert len(lines) == 1 + ds.sizes["design"]
    for name in ("bands.png", "histogram.png", "scatter.png", "sensitivity.png"):
        assert (out / name).read_bytes()[:4] == b"\x89PNG"


def test_write_report_bad_out_dir_writes_nothing(tmp_path):
    afile = tmp_path / "a_file"
    afile.write_text("x")
    with pytest.raises(ParameterError, match="not a directory"):
        rp.write_report(jump_study(), afile)
    with pytest.raises(ParameterError, match="is a file"):
        rp.write_report(jump_study(), afile / "sub")
    assert afile.read_text() == "x" and sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]
    with pytest.raises(ParameterError, match="no such"):
        rp.write_report(tmp_path / "missing.zarr", tmp_path / "out")
    assert not (tmp_path / "out").exists()


@pytest.mark.filterwarnings("ignore::zarr.errors.UnstableSpecificationWarning")   # zarr 3: string dtypes
@pytest.mark.filterwarnings("ignore::zarr.errors.ZarrUserWarning")                 # consolidated metadata
def test_write_report_from_zarr_store(tmp_path):
    ds = jump_study()
    store = tmp_path / "s.zarr"
    ds.to_zarr(store)
    paths = rp.write_report(store, tmp_path / "out", band=(1000.0, 4000.0))
    rep = json.loads((tmp_path / "out" / "report.json").read_text())
    assert rep["designs"] == {"complete": 3, "total": 4}
    assert rep["jump"]["count"] == 1 and rep["band_rpm"] == [1000.0, 4000.0]
    assert rep["title"] == "synthetic train"
    csv = (tmp_path / "out" / "summary.csv").read_text().splitlines()
    assert [r.split(",")[0] for r in csv[1:]] == ["0", "1", "2"]
    assert str(tmp_path / "out" / "report.json") in paths


def test_figures_are_figures():
    from matplotlib.figure import Figure

    figs = rp.figures(jump_study(), threshold=2e-6)
    assert set(figs) == {"bands.png", "histogram.png", "scatter.png", "sensitivity.png"}
    assert all(isinstance(f, Figure) for f in figs.values())
    ax = figs["bands.png"].axes[0]
    assert "um" in ax.get_ylabel() and "um" in ax.get_title()
