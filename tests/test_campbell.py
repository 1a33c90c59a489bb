"""Campbell diagram, linear sweep and the CLI around them (campbell, sweep --method linear, modes --out)."""

import json

import equinox as eqx
import numpy as np
import pytest

import jaxgear as jg
from jaxgear import ParameterError
from jaxgear.analysis.campbell import campbell, excitation_orders
from jaxgear.analysis.linear import linear_response, linear_sweep
from jaxgear.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


# ---- numerics ------------------------------------------------------------------------
def test_ripple_crossing_of_mode_1(train_a200):
    res = campbell(train_a200, 1000, 20000, dof=2)
    f1 = float(jg.modes(train_a200, 2).frequencies_hz[0])
    assert f1 == pytest.approx(1469.9, abs=0.1)
    (c,) = [c for c in res.crossings if c.label == "ripple x1" and c.mode == 1]
    assert c.rpm == pytest.approx(60 * f1 / 12.0, rel=1e-12)
    assert c.rpm == pytest.approx(7350, abs=1.0)
    assert c.order == 12.0 and c.frequency_hz == pytest.approx(f1, rel=1e-12)


@pytest.mark.parametrize("dof", [2, 3])
def test_crossings_equal_60_fn_over_order(train_a200, dof):
    lo, hi, h = 1000.0, 20000.0, 3
    res = campbell(train_a200, lo, hi, dof=dof, harmonics=h)
    f = np.asarray(jg.modes(train_a200, dof).frequencies_hz)
    z1, z2, z3 = train_a200.teeth[:3]
    want = {}
    for name, order in (("m1", z1), ("m2", z1 * z3 / z2)):
        for k in range(1, h + 1):
            for i, fn in enumerate(f):
                r = 60.0 * fn / (k * order)
                if lo <= r <= hi:
                    want[(f"{name} x{k}", i + 1)] = r
    for i, fn in enumerate(f):
        r = 60.0 * fn / 12.0
        if lo <= r <= hi:
            want[("ripple x1", i + 1)] = r
    got = {(c.label, c.mode): c.rpm for c in res.crossings}
    assert got.keys() == want.keys()
    for key, r in want.items():
        assert got[key] == pytest.approx(r, rel=1e-12)
    assert [c.rpm for c in res.crossings] == sorted(c.rpm for c in res.crossings)
    np.testing.assert_allclose(res.frequencies_hz, f, rtol=1e-14)
    d = json.loads(json.dumps(res.to_dict()))
    assert len(d["crossings"]) == len(want) and len(d["orders"]) == 2 * h + 1
    assert d["model"] == ("drive" if dof == 2 else "general")


def test_orders_and_lines(train_a200):
    orders = excitation_orders(train_a200, harmonics=2)
    assert [o.label for o in orders] == ["m1 x1", "m1 x2", "m2 x1", "m2 x2", "ripple x1"]
    res = campbell(train_a200, 1000, 20000, harmonics=2)
    lines = res.lines([6000.0])
    np.testing.assert_allclose(lines[:, 0], [o.order * 100.0 for o in orders])
    assert res.crossing_speeds().shape == (5, 2)


@pytest.mark.parametrize("kw, needle", [
    (dict(rpm_min=2000, rpm_max=1000), "rpm_min < rpm_max"),
    (dict(rpm_min=-1, rpm_max=1000), "rpm_min < rpm_max"),
    (dict(rpm_min=1000, rpm_max=float("inf")), "finite"),
    (dict(rpm_min=1000, rpm_max=2000, harmonics=0), "harmonics"),
])
def test_bad_arguments(train_a200, kw, needle):
    with pytest.raises(ParameterError, match=needle):
        campbell(train_a200, **kw)


@pytest.mark.parametrize("dof", [2, 3])
def test_linear_sweep_equals_loop(train_a200, dof):
    rpm = np.array([3000.0, 7350.0, 14365.0])
    s = linear_sweep(train_a200, rpm, dof)
    # one speed at a time (compiled once: eager dispatch takes over a second per call)
    one = eqx.filter_jit(lambda system, r: linear_response(system, r, dof).rms())
    loop = np.stack([np.asarray(one(train_a200, r)) for r in rpm])
    assert s.shape == (3, dof)
    np.testing.assert_allclose(s, loop, rtol=1e-12, atol=0.0)


# ---- figures -------------------------------------------------------------------------
def test_figures_draw(train_a200):
    from jaxgear.output import figure_bytes
    from jaxgear.plotting import campbell_figure, mode_shapes_figure

    png = figure_bytes(campbell_figure(campbell(train_a200, 1000, 20000, dof=3), "t"))
    assert png[:4] == b"\x89PNG"
    png = figure_bytes(mode_shapes_figure(jg.modes(train_a200, 3), "t"))
    assert png[:4] == b"\x89PNG"


# ---- command line --------------------------------------------------------------------
def test_cli_campbell_json(capsys):
    code, out, _ = run(capsys, "campbell", "--rpm", "5000:8000", "--harmonics", "1", "--json")
    assert code == 0
    d = json.loads(out)
    assert [o["label"] for o in d["orders"]] == ["m1 x1", "m2 x1", "ripple x1"]
    got = {(c["label"], c["mode"]): c["rpm"] for c in d["crossings"]}
    f = d["frequencies_hz"]
    assert got == pytest.approx({("m1 x1", 2): 60 * f[1] / 20, ("ripple x1", 1): 60 * f[0] / 12})


def test_cli_campbell_text_and_out(capsys, tmp_path):
    code, out, _ = run(capsys, "campbell", "--rpm", "1000:20000", "--out", str(tmp_path / "c"))
    assert code == 0 and "ripple x1" in out and "7349.6" in out
    assert (tmp_path / "c" / "campbell.png").stat().st_size > 1000
    assert json.loads((tmp_path / "c" / "campbell.json").read_text())["crossings"]


@pytest.mark.parametrize("argv, needle", [
    (["--rpm", "1000"], "write the range as A:B"),
    (["--rpm", "9000:1000"], "need start < stop"),
    (["--harmonics", "0"], "--harmonics"),
])
def test_cli_campbell_bad_options(capsys, argv, needle):
    code, out, err = run(capsys, "campbell", *argv)
    assert code == 2 and out == "" and needle in err


def test_cli_sweep_linear_json(capsys, train_a200):
    code, out, _ = run(capsys, "sweep", "--method", "linear", "--rpm", "4000:8000:2000", "--json")
    assert code == 0
    d = json.loads(out)
    assert d["method"] == "linear" and d["rpm"] == [4000.0, 6000.0, 8000.0]
    assert d["coordinates"] == ["m1", "m2"]
    want = linear_sweep(train_a200, d["rpm"], 2).T * 1e6
    np.testing.assert_allclose(d["rms_um"], want, rtol=1e-12)
    assert d["timing_s"]["warm"] >= 0


def test_cli_sweep_linear_3dof_out(capsys, tmp_path):
    code, out, _ = run(capsys, "sweep", "--method", "linear", "--model", "3dof", "--rpm", "4000:8000:1000",
                       "--out", str(tmp_path))
    assert code == 0 and "driveline" in out
    assert (tmp_path / "sweep.png").exists() and (tmp_path / "sweep.csv").exists()


def test_cli_modes_out(capsys, tmp_path):
    code, out, _ = run(capsys, "modes", "--out", str(tmp_path / "m"))
    assert code == 0 and "g23" in out and "m1, m2" in out
    assert (tmp_path / "m" / "mode_shapes.png").stat().st_size > 1000
    d = json.loads((tmp_path / "m" / "modes.json").read_text())
    assert d["bodies"] == ["g1", "g23", "g4"] and d["coordinates"] == ["m1", "m2"]


@pytest.mark.parametrize("sub", ["file", "file/below"])
def test_cli_modes_out_on_a_file(capsys, tmp_path, sub):
    f = tmp_path / "file"
    f.write_text("keep")
    code, out, err = run(capsys, "modes", "--out", str(tmp_path / sub))
    assert code == 2 and out == ""
    assert "--out" in err and "file" in err
    assert f.read_text() == "keep" and sorted(p.name for p in tmp_path.iterdir()) == ["file"]
