"""Figures and helpers of a loaded tooth contact solution (jaxgear.plotting.contact).

The helpers are checked against the solution's own totals: the tooth pairs' forces
add up to the mesh force at every cycle point, and one tooth pair followed across the
cycle wraps carries a load that starts and ends at zero and runs on without a jump.
"""

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from jaxgear.plotting import contact as P  # noqa: E402
from jaxgear._errors import ParameterError  # noqa: E402
from jaxgear.contact import ltca as L  # noqa: E402

FORCE = 6954.0          # mesh 1 at 200 N m (N)
FAST = dict(cycle_points=32, line_points=16)


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def pair():
    return L.paper_gear_pair(1)


@pytest.fixture(scope="module")
def sol_c(pair):
    return L.solve_contact(pair, L.table3_modifications("C")[0], FORCE, **FAST)


@pytest.fixture(scope="module")
def sol_plain(pair):
    return L.solve_contact(pair, L.Modifications(), FORCE, **FAST)


@pytest.mark.parametrize("which", ["sol_c", "sol_plain"])
def test_pair_loads_sum_to_the_mesh_force(which, request):
    sol = request.getfixturevalue(which)
    f = P.pair_loads(sol)
    assert f.shape == np.asarray(sol.width).shape[:2]
    assert np.all(f >= 0)
    # independent sum over every slice of the solution
    total = np.einsum("ijk,ijk->i", np.asarray(sol.width), np.asarray(sol.load))
    np.testing.assert_allclose(f.sum(axis=1), total, rtol=1e-12)
    np.testing.assert_allclose(f.sum(axis=1), float(np.asarray(sol.force)), rtol=1e-6)
    # a helical mesh with eps_alpha + eps_beta = 3.5: at least two pairs carry load
    assert np.all(np.sum(f > 1e-3 * FORCE, axis=1) >= 2)


def test_peak_and_mean_line_load(sol_c):
    w, q = np.asarray(sol_c.width), np.asarray(sol_c.load)
    peak, mean = P.peak_line_load(sol_c), P.mean_line_load(sol_c)
    assert peak.shape == mean.shape == (FAST["cycle_points"],)
    np.testing.assert_allclose(mean * w.sum(axis=(1, 2)), FORCE, rtol=1e-9)
    assert np.all(peak >= mean)
    assert np.all(peak == np.max(np.where(w > 0, q, 0), axis=(1, 2)))


def test_line_positions_follow_contact_grid(sol_c, pair):
    c = P.line_positions(sol_c, pair)
    s, z, w = (np.asarray(getattr(sol_c, n)) for n in ("s", "z", "width"))
    t = math.tan(float(pair.base_helix_angle))
    on = w > 0
    np.testing.assert_allclose((c[..., None] + z * t)[on], s[on], atol=1e-12)
    # line j at rho -> 1 reaches where line j + 1 is at rho = 0
    pbt = float(pair.base_pitch)
    np.testing.assert_allclose(c[-1, :-1] + pbt / c.shape[0], c[0, 1:], atol=1e-12)
    other = L.paper_gear_pair(2)
    with pytest.raises(ParameterError, match="pair"):
        P.line_positions(sol_c, other)


@pytest.mark.parametrize("which", ["sol_c", "sol_plain"])
def test_tooth_passage(which, request, pair):
    sol = request.getfixturevalue(which)
    p = P.tooth_passage(sol, pair)
    n, lines = P.pair_loads(sol).shape
    assert p.force.size == n * lines
    # the untrimmed passage visits every (cycle point, line) once, so at each cycle
    # point its samples add up to the mesh force
    per_point = np.bincount(p.cycle_index, weights=p.force, minlength=n)
    np.testing.assert_allclose(per_point, FORCE, rtol=1e-6)
    # time and roll position run on evenly through the wraps
    np.testing.assert_allclose(np.diff(p.time), 1.0 / n, atol=1e-12)
    np.testing.assert_allclose(np.diff(p.roll), float(pair.base_pitch) / n, atol=1e-12)
    # starts and ends out of contact, and covers the whole passage
    first, last = P.contact_limits(pair)
    assert p.force[0] == 0.0 and p.force[-1] == 0.0
    on = p.force > 0
    assert p.roll[on].min() >= first - 1e-12 and p.roll[on].max() <= last + 1e-12
    assert p.roll[0] < first and p.roll[-1] > last
    # near the first and last touch (2.5% of the passage: a contact line about 2 mm
    # long at a corner of the zone) the pair carries little of the load
    ends = (p.roll < first + 0.025 * (last - first)) | (p.roll > last - 0.025 * (last - first))
    assert np.sum(ends) >= 2
    assert p.force[ends].max() < 0.05 * FORCE
    # continuous across every cycle wrap: the step there matches the steps either side
    wraps = np.flatnonzero(np.diff(p.line) != 0)
    assert wraps.size == lines - 1
    for k in wraps:
        if 1 <= k and k + 2 < p.force.size:
            predicted = 2 * p.force[k] - p.force[k - 1]          # linear extrapolation
            assert abs(p.force[k + 1] - predicted) < 0.005 * FORCE, (k, p.force[k - 1:k + 3])
    # no jump anywhere bigger than a small fraction of Fbar
    assert np.max(np.abs(np.diff(p.force))) < 0.03 * FORCE
    # trimmed: from the last zero before contact to the first zero after it
    t = P.tooth_passage(sol, pair, trim=True)
    assert t.force[0] == 0.0 and t.force[-1] == 0.0
    assert np.all(t.force[1:-1] > 0)
    np.testing.assert_allclose(t.force.sum(), p.force.sum())


def test_load_at_picks_the_nearest_cycle_point(sol_c):
    n = FAST["cycle_points"]
    assert P.load_at(sol_c, 0.0).index == 0
    assert P.load_at(sol_c, 0.26).index == round(0.26 * n)
    assert P.load_at(sol_c, 0.999).index == 0          # periodic: next to rho = 1 = 0
    at = P.load_at(sol_c, 0.5)
    assert at.rho == pytest.approx(0.5)
    np.testing.assert_array_equal(at.load, np.asarray(sol_c.load)[n // 2])
    np.testing.assert_allclose(np.sum(at.width * at.load), FORCE, rtol=1e-6)


@pytest.mark.parametrize("bad", [1.5, -0.1, 1.0, float("nan"), float("inf"), "half"])
def test_bad_instant_is_refused(bad, sol_c, pair):
    with pytest.raises(ParameterError, match="instant"):
        P.load_at(sol_c, bad)
    with pytest.raises(ParameterError, match="instant"):
        P.load_map_figure(sol_c, pair, bad)


def test_bad_instant_message_names_the_value(sol_c, pair):
    with pytest.raises(ParameterError, match=r"instant = 1\.5"):
        P.load_map_figure(sol_c, pair, 1.5)
    with pytest.raises(ParameterError, match=r"instant = nan"):
        P.load_map_figure(sol_c, pair, float("nan"))


def _colorbars(fig):
    return [a for a in fig.axes if a.get_label() == "<colorbar>"]


def test_load_map_figure(sol_c, pair):
    fig = P.load_map_figure(sol_c, pair, 0.25, title="train C, mesh 1")
    assert isinstance(fig, matplotlib.figure.Figure)
    assert len(fig.axes) == 3                         # map, line loads, colorbar
    cbs = _colorbars(fig)
    assert len(cbs) == 1 and "N/mm" in cbs[0].get_ylabel()
    ax, ax2 = (a for a in fig.axes if a not in cbs)
    assert "z (mm)" in ax.get_xlabel() and "s (mm)" in ax.get_ylabel()
    assert "rho = 0.250" in ax.get_title() and "6954 N" in ax.get_title()
    # the zone of contact is outlined at s_A..s_E by -b/2..b/2 (in mm)
    s_a, s_e = (float(v) * 1e3 for v in pair.path)
    half_b = float(pair.face_width_m) * 1e3 / 2
    (rect,) = [p for p in ax.patches if p.get_label() == "zone of contact"]
    assert rect.get_xy() == pytest.approx((-half_b, s_a))
    assert rect.get_height() == pytest.approx(s_e - s_a)
    # the line-load panel: one curve per line in the zone, peaking at the solution's peak
    at = P.load_at(sol_c, 0.25)
    in_zone = int(np.sum(np.any(at.width > 0, axis=1)))
    curves = [ln for ln in ax2.get_lines() if ln.get_label().startswith("line n")]
    assert len(curves) == in_zone
    top = max(np.max(ln.get_ydata()) for ln in curves)
    assert top == pytest.approx(np.max(np.where(at.width > 0, at.load, 0)) * 1e-3)
    fig.canvas.draw()


def test_load_cycle_figure(sol_c, pair):
    fig = P.load_cycle_figure(sol_c, pair, title="train C, mesh 1")
    assert isinstance(fig, matplotlib.figure.Figure)
    assert len(fig.axes) == 3
    a1, a2, a3 = fig.axes
    (total,) = [ln for ln in a1.get_lines() if ln.get_label() == "total"]
    np.testing.assert_allclose(total.get_ydata(), FORCE, rtol=1e-6)
    assert "N/mm" in a2.get_ylabel() and "(mm)" in a3.get_xlabel()
    (passage,) = [ln for ln in a3.get_lines() if ln.get_label() == "force of the pair"]
    assert passage.get_ydata()[0] == 0.0 and passage.get_ydata()[-1] == 0.0
    fig.canvas.draw()
