"""The figures people look at: units on the axes, ranges set by the physics, reference
lines named, labels clear of the curves and of each other.

Each test draws from a tiny synthetic result whose content is known (a sum of sines at
given mesh frequencies, a step reversal) so that what the axes must show follows from
the input, not from a stored image.
"""

import types

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from jaxgear import plotting as P  # noqa: E402

B = np.array([169e-6, 120e-6])          # train A's half backlashes (m)
FM = np.array([1666.7, 670.7])          # its mesh frequencies at 5000 rpm (Hz)
DT = 1e-5                                # 100 kHz sampling: Nyquist 50 kHz


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def _history(offset_um=(10.0, 20.0), amp_um=(0.3, 0.8), duration=0.1):
    """Deflections b_j + offset + a mesh-frequency sine (and its 2nd harmonic), in m."""
    t = np.arange(0.0, duration, DT)
    q = np.stack([B[j] + 1e-6 * (offset_um[j] + amp_um[j] * np.sin(2 * np.pi * FM[j] * t)
                                 + 0.1 * amp_um[j] * np.sin(4 * np.pi * FM[j] * t + 0.3))
                  for j in range(2)], axis=1)
    k = np.array([6.0e8, 6.5e8])
    force = (q - B) * k
    return types.SimpleNamespace(t=t, q=q, force=force, half_backlash=B, mean_force=(offset_um * k * 1e-6),
                                 names=("m1", "m2"), rpm=5000.0)


def _data_range(ax):
    ys = [np.asarray(ln.get_ydata(), float) for ln in ax.get_lines() if ln.get_linestyle() == "-"]
    ys += [np.asarray(c.get_paths()[0].vertices[:, 1]) for c in ax.collections]
    y = np.concatenate(ys)
    return y.min(), y.max()


@pytest.mark.parametrize("given", [True, False])
def test_simulate_figure_deflection_axes_in_um_and_filled(given):
    h = _history()
    fig = P.time_history_figure(h, "t", mesh_frequencies_hz=FM if given else None)
    ax = np.array(fig.axes).reshape(4, 2)
    for j in range(2):
        q_um = (h.q[:, j] - B[j]) * 1e6     # the deflection past the backlash
        for row in (0, 1):                  # whole run and zoom: deflection in um
            a = ax[row, j]
            assert a.get_ylabel() == f"q{j + 1} - b{j + 1} (um)"
            lo, hi = a.get_ylim()
            dlo, dhi = _data_range(a)
            assert lo <= dlo and dhi <= hi
            assert (dhi - dlo) >= 0.5 * (hi - lo)      # the motion fills the axis
        assert np.isclose(_data_range(ax[0, j])[0], q_um.min(), atol=1e-9)
        assert np.isclose(_data_range(ax[0, j])[1], q_um.max(), atol=1e-9)
        # the drive flank lies 10-20 um below a sub-um motion: named, not drawn
        assert not [ln for ln in ax[0, j].get_lines() if ln.get_linestyle() in ("--", "-.")]
        assert "off scale" in ax[0, j].get_title(loc="left")
        assert ax[2, j].get_ylabel() == f"F{j + 1} (kN)"


def test_simulate_figure_zoom_spans_the_last_mesh_cycles():
    h = _history()
    fig = P.time_history_figure(h, mesh_frequencies_hz=FM, cycles=5)
    ax = np.array(fig.axes).reshape(4, 2)
    for j in range(2):
        x = ax[2, j].get_lines()[0].get_xdata()     # ms from the window start
        assert x[-1] - x[0] == pytest.approx(5e3 / FM[j], abs=2e3 * DT)


def test_simulate_figure_draws_the_backlash_where_the_motion_reaches_it():
    h = _history(offset_um=(0.5, 20.0), amp_um=(2.0, 0.8))   # mesh 1 leaves the drive flank
    fig = P.time_history_figure(h, mesh_frequencies_hz=FM)
    a = fig.axes[0]
    dashed = [ln for ln in a.get_lines() if ln.get_linestyle() == "--"]
    assert [float(ln.get_ydata()[0]) for ln in dashed] == [pytest.approx(0.0)]   # q1 = b1
    assert "drive flank" in dashed[0].get_label()
    assert a.get_legend() is not None and "drive flank" in a.get_legend().get_texts()[0].get_text()
    lo, hi = a.get_ylim()
    assert lo < 0.0 < hi


def test_simulate_zoom_without_mesh_frequencies_reads_the_signals_own_line():
    """With no mesh frequencies given, the zoom's frequency is the one estimate of the
    package (analysis.signals.dominant_frequency, between the bins): 1666.7 and 670.7 Hz
    to 0.1 %, where the spectrum's bins of this 0.05 s record are 20 Hz apart."""
    import re

    fig = P.time_history_figure(_history(), mesh_frequencies_hz=None)
    titles = [a.get_title(loc="left") for a in fig.axes]
    for j in range(2):
        (zoom,) = [t for t in titles if t.startswith(f"(b{j + 1})")]
        f = float(re.search(r"\(([0-9.]+) Hz", zoom).group(1))
        assert f == pytest.approx(FM[j], rel=1e-3)


@pytest.mark.parametrize("given", [True, False])
def test_simulate_spectrum_range_set_by_the_mesh_frequencies(given):
    h = _history()
    fig = P.time_history_figure(h, mesh_frequencies_hz=FM if given else None)
    nyquist = 0.5 / DT
    for a in np.array(fig.axes).reshape(4, 2)[3]:
        top_hz = a.get_xlim()[1] * 1e3
        assert FM.max() < top_hz < nyquist / 5       # shows the meshes, not 50 kHz of nothing
        assert a.get_xlabel() == "frequency (kHz)" and a.get_ylabel().endswith("(um)")
        assert a.get_yscale() == "log"
    assert fig.axes[6].get_xlim()[1] * 1e3 > 2 * FM.max()  # their second harmonic too


def test_spectrum_limit_closed_forms():
    t = np.arange(0.0, 0.2, DT)
    x = np.sin(2 * np.pi * 1000.0 * t)
    fr = np.fft.rfftfreq(t.size, DT)
    from jaxgear.output import spectrum

    _, a = spectrum(x, DT)
    assert P.spectrum_limit_hz(fr, a, [1000.0]) == pytest.approx(3500.0)
    assert 1000.0 < P.spectrum_limit_hz(fr, a) <= 1500.0 + 2 * fr[1]
    assert P.spectrum_limit_hz(fr, a, [40e3]) == pytest.approx(fr[-1])    # never past Nyquist


def test_simulate_figure_accepts_a_real_time_history(train_a200):
    import jaxgear as jg

    h = jg.simulate(train_a200, jg.make_model("nti"), 5000.0, 0.01)
    fm = np.asarray(train_a200.mesh_orders) * 5000.0 / 60.0
    fig = P.time_history_figure(h, mesh_frequencies_hz=fm)
    dt = float(h.t[1] - h.t[0])
    for a in np.array(fig.axes).reshape(4, 2)[3]:
        assert fm.max() < a.get_xlim()[1] * 1e3 < 0.5 / dt


def test_waterfall_uses_a_log_colour_scale_with_a_unit():
    from matplotlib.colors import LogNorm

    f = np.linspace(0.0, 6000.0, 200)
    rpm = np.arange(9400.0, 11501.0, 100.0)
    amps = np.array([2e-5 * np.exp(-((f - 0.13 * r) / 40.0) ** 2) for r in rpm])
    fig = P.waterfall_figure(rpm, f, amps, "w", marks=[(1470.0, "fn1")])
    im = fig.axes[0].images[0]
    assert isinstance(im.norm, LogNorm)
    assert im.norm.vmax == pytest.approx(amps.max() * 1e6)
    assert im.norm.vmin == pytest.approx(1e-3 * amps.max() * 1e6)
    assert "um" in fig.axes[1].get_ylabel()           # the colour bar
    assert fig.axes[0].get_xlabel() == "frequency (kHz)"


# ---- transients ----------------------------------------------------------------------
def _transient(times=(0.05,)):
    dt = 2e-5
    t = np.arange(0.0, 0.2, dt)
    ts = times[0]
    s = np.where(t < ts, 1.0, -1.0)
    ring = np.exp(-np.maximum(t - ts, 0.0) / 0.03) * np.sin(2 * np.pi * 60.0 * t) * (t > ts)
    rel = np.stack([B[j] * (1.05 * s + 0.6 * ring) for j in range(2)], axis=1)
    q = np.c_[rel, 1e-3 * s]
    force = np.stack([7e3 * s + 500 * np.sin(2 * np.pi * 1500 * t), 18e3 * s], axis=1)
    h = types.SimpleNamespace(t=t, relative=rel, half_backlash=B, q=q, force=force,
                              names=("m1", "m2", "driveline"))
    return types.SimpleNamespace(history=h, scenario=types.SimpleNamespace(times=list(times)),
                                 reference_force=np.array([7e3, 18e3]))


@pytest.mark.parametrize("which", ["displacement_figure", "force_figure", "spectrogram_figure"])
@pytest.mark.parametrize("times", [(0.05,), (0.05, 0.12)])
def test_transient_reference_lines_are_named_in_a_legend_off_the_data(which, times):
    from jaxgear import _plot_transient as T

    fig = getattr(T, which)(_transient(times), "t")
    fig.canvas.draw()
    checked = 0
    for a in fig.axes:
        if a.get_label() == "<colorbar>":
            continue
        lines = a.get_lines()
        ref = [ln for ln in lines if ln.get_linestyle() in ("--", ":", "-.")]
        if not ref:
            continue
        leg = a.get_legend()
        assert leg is not None, a.get_title(loc="left")
        texts = {x.get_text() for x in leg.get_texts()}
        for ln in ref:
            # named, or styled like a named line of the same panel (the second of +-1)
            twins = [o for o in ref if o.get_linestyle() == ln.get_linestyle() and o.get_color() == ln.get_color()]
            assert any(o.get_label() in texts for o in twins), (a.get_title(loc="left"), ln.get_label())
            checked += 1
        assert any(x.startswith("t*") for x in texts)
        # the legend sits above the data area
        assert leg.get_window_extent().y0 >= a.get_window_extent().y1 - 1.0
    assert checked >= 2 * len(times)


# ---- sweeps --------------------------------------------------------------------------
def _branch(center):
    rpm = np.arange(4000.0, 20001.0, 100.0)
    rms = np.stack([1e-6 * (1 + 20 / (1 + ((rpm - center) / 300) ** 2))] * 2, axis=1)
    return types.SimpleNamespace(rpm=rpm, rms=rms)


def _overlap(a, b):
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def test_sweep_figure_title_and_resonance_labels_clear_of_curves():
    curves = [("up", _branch(7300.0), {"color": "C0"}), ("down", _branch(6800.0), {"color": "C0", "ls": ":"})]
    res = [(4430.0, "fm1 = fn1"), (7350.0, "fe = fn1"), (7450.0, "fm2 = fn3"), (7500.0, "fe = fn3"),
           (14400.0, "fm2 = fn2"), (30000.0, "out of range")]
    fig = P.sweep_figure(curves, res, "Fig. X: 200 Nm", train="A", backlash="exact")
    title = fig._suptitle.get_text()
    assert "train A" in title and "exact backlash" in title
    fig.canvas.draw()
    top = fig.axes[0]
    box = top.get_window_extent()
    labels = [t for t in top.texts]
    assert sorted(t.get_text() for t in labels) == sorted(lab for _, lab in res[:-1])
    from matplotlib.text import Text

    ext = [Text.get_window_extent(t) for t in labels]      # the text, not its leader
    for e in ext:                             # in the top margin, over no curve
        assert e.y0 >= box.y1
    for i in range(len(ext)):
        for k in range(i + 1, len(ext)):
            assert not _overlap(ext[i], ext[k]), (labels[i].get_text(), labels[k].get_text())
    leg = top.get_legend().get_window_extent()
    assert all(not _overlap(leg, a.get_window_extent()) for a in fig.axes)


def test_backlash_text_names_the_law(train_a200):
    import jaxgear as jg

    assert P.backlash_text(jg.make_model("nti")) == "exact backlash"
    assert P.backlash_text(jg.make_model("nti", "smooth", width=0.5e-6)) == "smooth backlash (0.5 um)"
    assert P.sweep_title("Fig. 11: trains A-C", "A-C", "exact") == "Fig. 11: trains A-C; exact backlash"


def test_orbit_figures_draw_every_branch_and_compress_huge_multipliers():
    """branch.png draws one line set per branch and marks limits; multipliers beyond 10 are drawn
    at radius 1 + log10 |mu| with their angle kept, the unit circle unchanged."""
    from jaxgear import _plot_orbits as O

    mu = np.array([0.5j, -1e3, 10.0 * np.exp(0.3j), 1e38])
    d = O.compress_radius(mu)
    np.testing.assert_allclose(np.abs(d), [0.5, 4.0, 2.0, 39.0])
    np.testing.assert_allclose(np.angle(d[:3]), np.angle(mu[:3]))
    lim = types.SimpleNamespace(kind="limit", value=7062.6, rms=np.array([7.5e-6, 5.8e-6]),
                                multipliers=np.array([1e-6, 0, 0, 0], complex))

    def branch(v, stable, bifs=()):
        return types.SimpleNamespace(values=np.asarray(v, float), rms=np.c_[np.asarray(v) * 1e-9, np.asarray(v) * 5e-10],
                                     stable=np.asarray(stable), parameter="rpm", names=("m1", "m2"),
                                     bifurcations=list(bifs),
                                     multipliers=np.tile(np.array([1e30 if not stable[0] else 0.5, 0, 0, 0], complex),
                                                         (len(v), 1)))

    brs = [branch([5000, 6000, 7062.6], [True] * 3, [lim]), branch([6500, 7000], [False] * 2)]
    fig = O.branch_figure(brs, labels=["from start", "middle"])
    labels = fig.axes[0].get_legend_handles_labels()[1]
    assert "periodic orbits, stable, from start" in labels and "periodic orbits, unstable, middle" in labels
    assert any("limit" in t for t in labels)
    fig2 = O.multipliers_figure(brs)
    assert fig2.axes[0].get_xlim()[1] < 40 and "log10" in fig2.axes[0].get_xlabel()
    plt.close("all")


# ---- what a user reads: labels that do not collide, layouts of any size, names -------
PLANET = ("stage.sp1", "stage.rp1", "stage.sp2", "stage.rp2", "stage.sp3", "stage.rp3")


def _texts(fig):
    from matplotlib.text import Text

    return [t.get_text() for t in fig.findobj(Text) if t.get_visible() and t.get_text()]


def _sensitivity_payload(names, el, fd=True):
    p = dict(gradient={n: 1.0 for n in names}, elasticity=dict(zip(names, el)),
             values={n: 2.0 for n in names}, objective=4.0, rpm={"min": 5000.0, "max": 9000.0, "count": 41},
             branch="up", kind="band-rms")
    if fd:           # p FD / J = 2 FD / 4: the elasticity again, 1 % off
        p["finite_difference"] = {n: 2.0 * e * 1.01 for n, e in zip(names, el)}
    return p


@pytest.mark.parametrize("first", [-0.8, 0.8])
def test_sensitivity_names_do_not_overlap_and_the_legend_tells_the_sign(first):
    """Dotted graph names as row labels that never overlap; each colour of the legend is the
    colour of the bars of its sign, whichever sign the first bar has."""
    from matplotlib.patches import Patch, Rectangle

    names = ["body.g1.inertia", "body.g23.inertia", "body.g4.inertia", "mesh.m1.kbar", "mesh.m2.kbar",
             "mesh.m1.half_backlash", "shaft.driveline.stiffness", "ze", "ripple"]
    el = [first, 0.3, 0.5, -1.2, 0.05, 0.0, -0.02, 0.4, 1.0]
    fig = P.sensitivity_figure(_sensitivity_payload(names, el))
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    (ax,) = fig.axes
    ticks = [t for t in ax.get_xticklabels() + ax.get_yticklabels() if t.get_text() in names]
    assert sorted(t.get_text() for t in ticks) == sorted(names)          # on whichever axis
    boxes = [t.get_window_extent(r) for t in ticks]
    for i in range(len(boxes)):
        for k in range(i + 1, len(boxes)):
            assert not _overlap(boxes[i], boxes[k]), (ticks[i].get_text(), ticks[k].get_text())
    page = fig.bbox
    assert all(page.x0 <= b.x0 and b.x1 <= page.x1 for b in boxes)      # no name cut off
    # the legend: which colour means which sign
    leg = fig.legends[0] if fig.legends else ax.get_legend()
    meaning = {}
    for h, t in zip(leg.legend_handles, leg.get_texts()):
        if isinstance(h, Patch):
            meaning[matplotlib.colors.to_hex(h.get_facecolor())] = t.get_text()
    bars = [p for p in ax.patches if isinstance(p, Rectangle)]
    assert len(bars) == len(names)
    by_row = sorted(bars, key=lambda b: b.get_y())          # the first name is at the top (y = 0)
    for b, e, n in zip(by_row, el, names):
        text = meaning[matplotlib.colors.to_hex(b.get_facecolor())]
        want = "> 0" if e > 0 else "< 0" if e < 0 else "= 0"
        assert want in text, (n, e, text)
        assert b.get_width() == pytest.approx(e)
    assert len(meaning) == 3                                  # +, - and the exact zero
    assert any(t.get_text() == "central differences" for t in leg.get_texts())


def _transient_n(m, names):
    dt = 1e-4                                # 5 kHz Nyquist: the spectrogram's default top
    t = np.arange(0.0, 0.12, dt)
    s = np.where(t < 0.05, 1.0, -1.0)
    b = np.linspace(50e-6, 60e-6, m)
    ring = np.exp(-np.maximum(t - 0.05, 0.0) / 0.03) * np.sin(2 * np.pi * 60.0 * t) * (t > 0.05)
    rel = np.stack([b[j] * (1.05 * s + 0.6 * ring) for j in range(m)], axis=1)
    h = types.SimpleNamespace(t=t, relative=rel, half_backlash=b, q=np.c_[rel, 1e-3 * s],
                              force=np.stack([7e3 * s] * m, axis=1), names=tuple(names[:m]) + ("output",))
    return types.SimpleNamespace(history=h, scenario=types.SimpleNamespace(times=[0.05]),
                                 reference_force=np.full(m, 7e3))


def _panels(fig):
    return [a for a in fig.axes if a.get_visible() and a.get_label() != "<colorbar>"]


def test_mesh_grid_rows_of_at_most_three():
    for n in range(1, 13):
        cols, rows = P.mesh_grid(n)
        assert cols <= 3 and rows == -(-n // 3)                 # as few rows as three columns allow
        assert 0 <= cols * rows - n < rows                      # filled evenly: no column left empty
    assert [P.mesh_grid(n) for n in (1, 2, 4, 6, 7)] == [(1, 1), (2, 1), (2, 2), (3, 2), (3, 3)]


@pytest.mark.parametrize("m", [1, 2, 6])
def test_spectrogram_panels_lie_in_a_grid_of_readable_size(m):
    """Each mesh's q/b over its spectrogram; at most 3 meshes side by side, so six meshes are
    2 rows x 3, not 6 panels in one 33-inch row (3973 x 853 px), and every panel keeps the
    size of the paper's two-mesh Fig. 15."""
    from jaxgear import _plot_transient as T

    fig = T.spectrogram_figure(_transient_n(m, PLANET + ("stage.sp4",)), "t")
    fig.canvas.draw()
    dpi = 120                                   # jaxgear.output.figure_bytes
    w, h = fig.get_size_inches() * dpi
    panels = _panels(fig)
    assert len(panels) == 2 * m
    cols = sorted({round(a.get_position().x0, 3) for a in panels})
    assert len(cols) == P.mesh_grid(m)[0] == min(m, 3)
    assert w <= 20 * dpi and h <= 22 * dpi and 0.5 <= w / h <= 2.5
    for a in panels:
        e = a.get_window_extent()
        assert e.width >= 3.0 * fig.dpi and e.height >= 2.0 * fig.dpi, a.get_title(loc="left")
    for j in range(m):                           # mesh j: its q/b panel right above its map
        name = PLANET[j] if j < 6 else "stage.sp4"
        top = [a for a in panels if a.get_ylabel().startswith(name + ":")]
        maps = [a for a in panels if a.get_title(loc="left").endswith(f"spectrogram of {name}")]
        assert len(top) == 1 and len(maps) == 1
        assert top[0].get_position().x0 == pytest.approx(maps[0].get_position().x0)
        assert top[0].get_position().y0 > maps[0].get_position().y1


def test_mode_shape_labels_say_0_for_round_off():
    """Entries below 1e-9 of a mode's largest are labelled 0, a real small entry keeps its value;
    on the planetary example, the sun and the carrier stand still in the planet modes 2, 3
    (their rotations are round-off, 1e-16) and are labelled 0."""
    shapes = np.array([[1.0, 9.37e-17], [-0.5, 1.0], [2e-5, -3e-12]])
    modes = types.SimpleNamespace(frequencies_hz=np.array([100.0, 200.0]), damping_ratios=np.array([0.01, 0.02]),
                                  body_shapes=shapes, bodies=("a", "b", "c"))
    fig = P.mode_shapes_figure(modes)
    labels = [[t.get_text() for t in a.texts] for a in fig.axes[:2]]
    assert labels == [["1", "-0.5", "2e-05"], ["0", "1", "0"]]

    import jaxgear as jg
    from jaxgear.examples import example_train

    m = jg.modes(example_train("planetary"))
    fig = P.mode_shapes_figure(m)
    bodies = list(m.bodies)
    for i in (1, 2):                             # the degenerate planet pair at 12164 Hz
        texts = [t.get_text() for t in fig.axes[i].texts]
        assert texts[bodies.index("sun")] == "0" and texts[bodies.index("carrier")] == "0"
        assert not any("e-1" in t for t in texts)


def _left_titles(fig):
    return [a.get_title(loc="left") for a in _panels(fig)] + [a.get_title(loc="right") for a in _panels(fig)]


def _one_panel_figures():
    from jaxgear import _plot_orbits as O
    from jaxgear import _plot_transient as T

    one = _transient_n(1, ("m1",))
    bare = types.SimpleNamespace(history=types.SimpleNamespace(**{**vars(one.history),
                                                                  "q": one.history.q[:, :1]}),
                                 scenario=one.scenario, reference_force=one.reference_force)
    return [("force, one mesh", T.force_figure(one)), ("displacement, no shaft", T.displacement_figure(bare)),
            ("branch, one coordinate", O.branch_figure(_s_branch(), coordinates=(0,)))]


def test_no_panel_letter_on_a_single_panel():
    """"(a)" only where there is a "(b)": one-panel figures carry no letter; a single mesh's
    several panels are (a), (b), ... not (a1), (a2)."""
    import re

    from jaxgear import _plot_orbits as O
    from jaxgear import _plot_transient as T

    for what, fig in _one_panel_figures():
        assert len(_panels(fig)) == 1, what
        assert not any(re.match(r"\(\w+\)", t) for t in _left_titles(fig)), (what, _left_titles(fig))
    h = _history()
    one = types.SimpleNamespace(**{**vars(h), "q": h.q[:, :1], "force": h.force[:, :1],
                                   "half_backlash": B[:1], "mean_force": h.mean_force[:1], "names": ("m1",)})
    lettered = {
        "simulate, one mesh": (P.time_history_figure(one, mesh_frequencies_hz=FM[:1]), ["(a)", "(b)", "(c)", "(d)"]),
        "spectrogram, one mesh": (T.spectrogram_figure(_transient_n(1, ("m1",))), ["(a)", "(b)"]),
        "force, two meshes": (T.force_figure(_transient()), ["(a)", "(b)"]),
        "branch, two coordinates": (O.branch_figure(_s_branch()), ["(a)", "(b)"]),
    }
    for what, (fig, want) in lettered.items():
        got = sorted(re.match(r"\(\w+\)", t).group(0) for t in _left_titles(fig) if re.match(r"\(\w+\)", t))
        assert got == want, (what, got)


def _s_branch():
    """An S-shaped branch (rms in m against rpm): folds at s = -1 (right, F1, 7133 rpm) and
    s = +1 (left, F2, 6867 rpm), each with the curve running on beside it."""
    s = np.linspace(-1.8, 1.8, 121)
    x = 7000.0 + 200.0 * (s ** 3 / 3 - s)
    rms = np.c_[8.0 + 3.0 * s, 0.8 * (8.0 + 3.0 * s)] * 1e-6
    bif = [types.SimpleNamespace(kind="fold", value=float(x[i]), rms=rms[i], multipliers=np.zeros(4))
           for i in (int(np.argmin(abs(s + 1))), int(np.argmin(abs(s - 1))))]
    return types.SimpleNamespace(values=x, rms=rms, stable=np.abs(s) > 1, parameter="rpm", names=("m1", "m2"),
                                 bifurcations=bif, multipliers=np.zeros((s.size, 4), complex))


def test_fold_labels_keep_off_the_curve():
    """branch.png: no fold label's text box holds a point of any drawn curve (each line
    sampled every 0.5 px along its path) or a marker, nor another label; each stays inside
    its panel and is joined to its fold by a leader."""
    from matplotlib.text import Text

    from jaxgear import _plot_orbits as O

    fig = O.branch_figure(_s_branch())
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    for ax in _panels(fig):
        labels = [t for t in ax.texts if t.get_text().startswith("F")]
        assert [t.get_text()[:3] for t in labels] == ["F1:", "F2:"]
        boxes = [Text.get_window_extent(t, r) for t in labels]
        assert not _overlap(*boxes)
        for t, box in zip(labels, boxes):
            for ln in ax.get_lines():
                xy = ln.get_transform().transform(np.column_stack([ln.get_xdata(), ln.get_ydata()]))
                if ln.get_linestyle() not in ("None", ""):
                    step = np.r_[0.0, np.cumsum(np.hypot(*np.diff(xy, axis=0).T))]
                    u = np.arange(0.0, step[-1], 0.5)
                    xy = np.column_stack([np.interp(u, step, xy[:, 0]), np.interp(u, step, xy[:, 1])])
                inside = ((xy[:, 0] > box.x0) & (xy[:, 0] < box.x1) & (xy[:, 1] > box.y0) & (xy[:, 1] < box.y1))
                assert not inside.any(), (t.get_text(), ln.get_label())
        frame = ax.get_window_extent(r)
        for t, box in zip(labels, boxes):
            assert frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1
            assert t.arrow_patch is not None


def test_graph_meshes_are_labelled_by_their_names():
    """A train whose meshes are not the paper's m1, m2 shows their names on every plot, never
    q1..q6 or F1..F6; the paper's train keeps q1, q2, F1, F2."""
    import re

    from jaxgear import _plot_orbits as O
    from jaxgear import _plot_transient as T

    paper = re.compile(r"(?<!\()\b(q|F|b|Fbar|fm)[1-9]\b")      # not the panel letters (b1)
    res = _transient_n(3, PLANET)
    h = _history()
    named = types.SimpleNamespace(**{**vars(h), "names": ("stage.sp1", "stage.rp1")})
    br = _s_branch()
    br_named = types.SimpleNamespace(**{**vars(br), "names": ("stage.sp1", "stage.rp1")})
    sweep_named = types.SimpleNamespace(rpm=br.values, rms=br.rms, names=("stage.sp1", "stage.rp1"))
    figs = {"displacements": T.displacement_figure(res), "forces": T.force_figure(res),
            "spectrograms": T.spectrogram_figure(res),
            "simulate": P.time_history_figure(named, mesh_frequencies_hz=[FM[0], FM[0]]),
            "branch": O.branch_figure(br_named), "sweep": P.sweep_figure([("up", sweep_named, {})])}
    for what, fig in figs.items():
        texts = [t for t in _texts(fig) if not re.match(r"(F|PD|NS|L)\d+: ", t)]   # F1: the first fold
        assert not [t for t in texts if paper.search(t)], (what, [t for t in texts if paper.search(t)])
        need = PLANET[:3] if what in ("displacements", "forces", "spectrograms") else PLANET[:2]
        for n in need:
            assert any(t.startswith(n + ":") for t in texts), (what, n)
    # two meshes of one frequency: one mark, both names
    marks = [t for t in _texts(figs["simulate"]) if t.startswith("fm")]
    assert set(marks) == {"fm stage.sp1 & stage.rp1"}
    # the paper's notation for the paper's meshes
    fig = T.force_figure(_transient())
    assert [a.get_ylabel() for a in _panels(fig)] == ["F1 (kN)", "F2 (kN)"]
    fig = O.branch_figure(br)
    assert [a.get_ylabel() for a in _panels(fig)] == ["q1 rms (um)", "q2 rms (um)"]


def test_displacement_figure_draws_the_load_shafts_twist():
    """The driveline panel shows the shaft that carries the load (the transient's
    ``driveline``), not the first shaft of the file: the compliant countershaft lists its
    countershaft first."""
    from jaxgear import _plot_transient as T
    from jaxgear.analysis.transient import driveline_column

    r = _transient_n(2, ("m1", "m2"))
    h = r.history
    counter, drive = 1e-4 * np.sin(2 * np.pi * 300.0 * h.t), h.q[:, 2]
    h.q, h.names = np.c_[h.q[:, :2], counter, drive], ("m1", "m2", "countershaft", "driveline")
    r.driveline = "driveline"
    r.driveline_index = driveline_column(h, "driveline")
    fig = T.displacement_figure(r)
    ax = _panels(fig)[2]
    np.testing.assert_allclose(ax.lines[0].get_ydata(), drive * 1e3)
    assert ax.get_ylabel() == "twist of driveline (mrad)"
