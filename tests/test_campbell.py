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


# ---- graph trains: meshes of one order, the axis set by what is drawn -------------------
def test_join_names_and_groups():
    from jaxgear.analysis.campbell import join_names, mesh_groups

    planet = ("stage.sp1", "stage.rp1", "stage.sp2", "stage.rp2", "stage.sp3", "stage.rp3")
    assert join_names(planet) == "stage.sp1-3 & stage.rp1-3"
    assert join_names(("m1", "m3")) == "m1 & m3"
    assert join_names(("m1",)) == "m1"
    # equal to round-off: one group; 0.1 % apart: two
    assert mesh_groups(("a", "b", "c"), (17.6, 17.6 * (1 + 1e-12), 17.6 * 1.001)) == [
        (17.6, ("a", "b")), (17.6 * 1.001, ("c",))]


def test_planetary_meshes_of_one_order_are_one_line_and_one_crossing_each():
    """Every mesh of a planetary stage has the order Zr Zs / (Zs + Zr) per sun revolution
    (24 x 66 / 90 = 17.6): one line per harmonic, one label, one crossing per mode, in the
    list and in the plot."""
    import re

    from matplotlib.text import Text

    from jaxgear.examples import example_train
    from jaxgear.plotting import campbell_figure

    train = example_train("planetary")
    lo, hi, h = 1000.0, 20000.0, 3
    res = campbell(train, lo, hi, harmonics=h)
    mesh = [o for o in res.orders if o.source != "ripple"]
    assert [o.order for o in mesh] == pytest.approx([17.6 * k for k in range(1, h + 1)], rel=1e-12)
    assert {o.source for o in mesh} == {"stage.sp1-3 & stage.rp1-3"}
    assert all(set(o.meshes) == set(train.mesh_names) and len(o.meshes) == 6 for o in mesh)
    f = np.asarray(jg.modes(train).frequencies_hz)
    want = sorted((60 * fn / (17.6 * k), k, i + 1) for k in range(1, h + 1) for i, fn in enumerate(f)
                  if lo <= 60 * fn / (17.6 * k) <= hi)
    want += [(60 * fn / 8.0, 0, i + 1) for i, fn in enumerate(f) if lo <= 60 * fn / 8.0 <= hi]   # ripple, Ze = 8
    assert len(res.crossings) == len(want) == 7
    got = sorted((c.rpm, c.mode) for c in res.crossings)
    want = sorted((r, i) for r, _, i in want)
    np.testing.assert_allclose([r for r, _ in got], [r for r, _ in want], rtol=1e-12)
    assert [i for _, i in got] == [i for _, i in want]
    fig = campbell_figure(res, "t")
    ax = fig.axes[0]
    sloped = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == 2 and ln.get_ydata()[1] != ln.get_ydata()[0]]
    assert len(sloped) == h + 1
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend.count("meshes stage.sp1-3 & stage.rp1-3") == 1
    texts = [t.get_text() for t in fig.findobj(Text)]
    alone = [t for t in texts if re.search(r"stage\.[sr]p\d(?!-\d)", t)]      # a mesh named on its own
    assert not alone


def _largest_empty_radius(ax):
    """The largest distance (axes fraction) from a point of the axes to the nearest drawn line."""
    inv = ax.transAxes.inverted()
    pts = []
    for ln in ax.get_lines():
        xy = inv.transform(ln.get_transform().transform(np.column_stack([ln.get_xdata(), ln.get_ydata()])))
        if len(xy) < 2:
            continue
        for a, b in zip(xy[:-1], xy[1:]):
            u = np.linspace(0.0, 1.0, 400)[:, None]
            pts.append(a + u * (b - a))
    p = np.concatenate(pts)
    p = p[(p[:, 0] >= 0) & (p[:, 0] <= 1) & (p[:, 1] >= 0) & (p[:, 1] <= 1)]
    g = np.stack(np.meshgrid(np.linspace(0, 1, 41), np.linspace(0, 1, 41)), axis=-1).reshape(-1, 2)
    d = np.min(np.hypot(g[:, None, 0] - p[None, :, 0], g[:, None, 1] - p[None, :, 1]), axis=1)
    return float(d.max())


def test_single_stage_campbell_has_no_big_empty_area():
    """One mesh and the ripple at Ze = 12 over 1000-20000 rpm: the flattest line (the ripple,
    12 x 20000 / 60 = 4000 Hz at the top speed) runs over the whole speed range instead of
    leaving the top at 10300 rpm, no point of the plot lies farther than 0.45 of its size from
    a drawn line (it was 0.8: the right half empty under a 1.25 fn axis), and the mode still
    sits in the lower half, not squashed."""
    from jaxgear.examples import example_train
    from jaxgear.plotting import campbell_figure

    train = example_train("single-stage")
    res = campbell(train, 1000, 20000)
    fn = float(res.frequencies_hz[0])
    fig = campbell_figure(res, "t")
    fig.canvas.draw()
    ax = fig.axes[0]
    assert _largest_empty_radius(ax) < 0.45
    top = ax.get_ylim()[1]
    assert 12 * 20000 / 60 <= top <= 1.02 * max(1.25 * fn, 12 * 20000 / 60)
    assert fn / top >= 0.25
    assert len(ax.texts) == len(res.orders) + 1              # every line and the mode labelled


def test_crossings_table_columns_align_with_grouped_labels():
    """Grouped mesh labels (the planetary's six meshes of one order) are longer than the
    order column once was: every row keeps the columns aligned."""
    from jaxgear.cli.campbell import crossings_table
    from jaxgear.examples import example_train

    text = crossings_table(jg.campbell(example_train("planetary"), 1000.0, 20000.0))
    rows = text.splitlines()
    assert any("&" in r for r in rows) and len({len(r) for r in rows}) == 1, text
