"""The paper's parameter studies (Figs. 2-12) as data, and the runs that redraw them.

Each study lists its cases (train, torque, ripple, order, inertia scaling, model);
:func:`run_figure` runs their up/down sweeps with continuation and returns
matplotlib figures plus a summary of the numbers worth quoting. Sweeps are cached per
process, so ``reproduce all`` runs each distinct case once.
"""

from __future__ import annotations

import numpy as np

from .analysis.metrics import MOTION_NAMES
from .model.equations import make_model
from .analysis.modes import modes
from .analysis.sweep import choose_windows, coexistence, record_steady, sweep_continuation
from .output import spectrum
from .model.presets import INERTIAS, paper_train

FIGURE_NAMES = ("fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10",
                "fig11", "fig12")

_CACHE: dict = {}
BACKLASH = "exact"          # the backlash law of every study here (make_model's default)


def case_system(train="A", torque=200.0, ripple=0.3, ze=12.0, i1_scale=1.0, i23_scale=1.0):
    """The paper's system for one case of a study (steady damping)."""
    import equinox as eqx

    s = paper_train(train, torque, ripple=ripple, ze=ze)
    if i1_scale != 1.0 or i23_scale != 1.0:
        s = eqx.tree_at(lambda s: (s.I1, s.I23), s,
                        (INERTIAS["I1"] * i1_scale, INERTIAS["I23"] * i23_scale))
    return s


def run_case(model="nti", rpm=(4000.0, 20000.0, 100.0), progress=None, max_measure_revs=8.0,
             **case):
    """Up and down sweeps of one case, cached. Returns (system, model, SweepResult).

    ``max_measure_revs`` caps the measuring window (see :func:`jaxgear.choose_windows`);
    the studies of the ripple order (Figs. 7-10) raise it to 24 so that the window is
    the whole fundamental period tau_f = 20.5 rev of their long-period motions.
    """
    key = (model, tuple(rpm), max_measure_revs, tuple(sorted(case.items())))
    if key not in _CACHE:
        system = case_system(**case)
        m = make_model(model, BACKLASH)
        grid = np.arange(rpm[0], rpm[1] + 0.5 * rpm[2], rpm[2])
        windows = choose_windows(system, grid, max_measure_revs=max_measure_revs)
        _CACHE[key] = (system, m, sweep_continuation(system, m, grid, direction="both",
                                                     windows=windows, progress=progress))
    return _CACHE[key]


def _resonances(system, ze, rpm_range, mesh=True):
    """(rpm, "fe = fn1") of the ripple and mesh orders meeting the modes in ``rpm_range``; the
    meshes named as in the plots (:func:`jaxgear.plotting.mesh_marks`: fm1, fm2 for the
    paper's m1, m2; meshes of one order, as in a planetary stage, once, by their names)."""
    from .model.graph import as_train
    from .plotting import mesh_marks, resonance_speeds

    f = np.asarray(modes(system).frequencies_hz)
    orders = {"fe": float(ze)}
    if mesh:
        orders.update({lab: o for o, lab in mesh_marks(system.mesh_orders, as_train(system).mesh_names)})
    return resonance_speeds(f, orders, rpm_range)


def _curves(label, result, color, marks=("^", "v")):
    from .plotting import updown_style

    up, down = updown_style(color, *marks)
    return [(f"{label} up", result["up"], up), (f"{label} down", result["down"], down)]


def _summary(result):
    up, down = result["up"], result["down"]
    return {
        "coexistence_q1_rpm": coexistence(result, 0),
        "coexistence_q2_rpm": coexistence(result, 1),
        "max_rms_um": {"up": (up.rms[:, :2].max(0) * 1e6).round(3).tolist(),
                       "down": (down.rms[:, :2].max(0) * 1e6).round(3).tolist()},
        "impacting_rpm": {lab: {f"mesh{j + 1}": br.rpm[br.motion[:, j] > 0].tolist()
                                for j in range(2)} for lab, br in (("up", up), ("down", down))},
    }


def run_figure(name: str, progress=None):
    """Run the study behind the paper's figure ``name``; returns (figures, summary).

    ``figures`` maps a file stem to a matplotlib Figure; ``summary`` holds the numbers
    (coexistence ranges, speeds with impacts) that the figure shows.
    """
    from . import plotting as P

    if name not in FIGURE_NAMES:
        raise ValueError(f"figure = {name!r}: choose one of {', '.join(FIGURE_NAMES)} or all")
    rng = (4000.0, 20000.0)
    if name == "fig2":
        s, _, nti = run_case("nti", progress=progress)
        _, _, ntv = run_case("ntv", progress=progress)
        fig = P.sweep_figure(_curves("NTI", nti, "C0") + _curves("NTV", ntv, "C3", ("<", ">")),
                             _resonances(s, 12, rng),
                             "Fig. 2: train A, 200 Nm, That = 0.3, Ze = 12", train="A", backlash=BACKLASH)
        return {"fig2": fig}, {"nti": _summary(nti), "ntv": _summary(ntv)}
    if name in ("fig3", "fig4"):
        j = 0 if name == "fig3" else 1
        figs, summ = {}, {}
        out = []
        for model in ("nti", "ntv"):
            s, m, res = run_case(model, progress=progress)
            rpm, t, q, f = record_steady(s, m, res["down"], [6150.0], windows=res.windows)
            out.append((model, rpm[0], t[0], q[0], f[0], s))
            summ[model] = {"rpm": float(rpm[0]),
                           "motion": [MOTION_NAMES[int(c)] for c in res["down"].motion[res["down"].at(6150.0)]]}
        figs[name] = _point_figure(out, j, f"Fig. {name[3:]}: upper branch at {out[0][1]:g} rpm, the grid"
                                           " speed nearest the paper's point A (6150 rpm)")
        return figs, summ
    if name == "fig5":
        curves, summ = [], {}
        for i, r in enumerate((0.0, 0.1, 0.2, 0.3)):
            s, _, res = run_case("nti", torque=70.0, ripple=r, progress=progress)
            curves += _curves(f"That = {r:g}", res, f"C{i}")
            summ[f"ripple_{r:g}"] = _summary(res)
        return {"fig5": P.sweep_figure(curves, _resonances(s, 12, rng),
                                       "Fig. 5: train A, 70 Nm, Ze = 12", train="A", backlash=BACKLASH)}, summ
    if name == "fig6":
        curves, summ = [], {}
        for i, tq in enumerate((70.0, 200.0)):
            s, _, res = run_case("nti", torque=tq, ripple=0.25, progress=progress)
            curves += _curves(f"{tq:g} Nm", res, f"C{i}")
            summ[f"torque_{tq:g}"] = _summary(res)
        return {"fig6": P.sweep_figure(curves, _resonances(s, 12, rng),
                                       "Fig. 6: train A, That = 0.25, Ze = 12", train="A", backlash=BACKLASH)}, summ
    if name in ("fig7", "fig8"):
        ripple = 0.1 if name == "fig7" else 0.3
        curves, summ, res_lines = [], {}, []
        for i, ze in enumerate((8.0, 15.0, 36.0)):
            s, _, res = run_case("nti", ripple=ripple, ze=ze, rpm=(2000.0, 20000.0, 100.0), max_measure_revs=24.0,
                                 progress=progress)
            curves += _curves(f"Ze = {ze:g}", res, f"C{i}")
            summ[f"ze_{ze:g}"] = _summary(res)
        res_lines = _resonances(s, 1e9, (2000.0, 20000.0))  # mesh-order resonances only
        return {name: P.sweep_figure(curves, res_lines, f"Fig. {name[3:]}: train A, 200 Nm, That = {ripple:g}",
                                     train="A", backlash=BACKLASH)}, summ
    if name == "fig9":
        figs, summ = {}, {}
        for ze in (36.0, 15.0, 8.0):
            s, m, res = run_case("nti", ripple=0.3, ze=ze, rpm=(2000.0, 20000.0, 100.0), max_measure_revs=24.0,
                                 progress=progress)
            fn1 = float(modes(s, 2).frequencies_hz[0])
            center = 60.0 * fn1 / ze
            down = res["down"]
            sel = down.rpm[(down.rpm >= 0.85 * center) & (down.rpm <= 1.05 * center)]
            rpm, t, q, _ = record_steady(s, m, down, sel, windows=res.windows)
            amps, fr = [], None
            for k in range(rpm.size):
                fr_k, a = spectrum(q[k, :, 0], t[k, 1] - t[k, 0])
                grid = np.linspace(0, 4.0 * fn1, 400)
                amps.append(np.interp(grid, fr_k, a))
                fr = grid
            figs[f"fig9_ze{ze:g}"] = P.waterfall_figure(
                rpm, fr, np.array(amps), f"Fig. 9: train A, q1 spectra, down sweep near fe = fn1, Ze = {ze:g}",
                marks=[(fn1, "fn1")])
            peak = np.array(amps).max(axis=1)
            summ[f"ze_{ze:g}"] = {"rpm": [float(rpm[0]), float(rpm[-1])],
                                  "max_harmonic_um": float(peak.max() * 1e6)}
        return figs, summ
    if name == "fig10":
        s, m, res = run_case("nti", ripple=0.3, ze=8.0, rpm=(2000.0, 20000.0, 100.0), max_measure_revs=24.0,
                             progress=progress)
        tau_f_revs = 1.0 / float(s.fundamental_order(8.0))
        rpm, t, q, f = record_steady(s, m, res["down"], [10650.0], windows=res.windows,
                                     revs=tau_f_revs)
        fig = _long_period_figure(t[0], q[0], f[0], s, rpm[0], tau_f_revs)
        return {"fig10": fig}, {"rpm": float(rpm[0]), "tau_f_revs": tau_f_revs,
                                "tau_f_ripple_periods": tau_f_revs * 8.0}
    if name == "fig11":
        curves, summ = [], {}
        for i, train in enumerate("ABC"):
            s, _, res = run_case("nti", train=train, progress=progress)
            curves += _curves(f"train {train}", res, f"C{i}")
            summ[train] = _summary(res)
        return {"fig11": P.sweep_figure(curves, _resonances(s, 12, rng),
                                        "Fig. 11: trains A-C, 200 Nm, That = 0.3, Ze = 12", train="A-C",
                                        backlash=BACKLASH)}, summ
    if name == "fig12":
        figs, summ = {}, {}
        for which in ("i1", "i23"):
            curves = []
            for i, sc in enumerate((0.8, 1.0, 1.5)):
                kw = {f"{which}_scale": sc}
                s, _, res = run_case("nti", ripple=0.25, progress=progress, **kw)
                curves += _curves(f"{which.upper()}/{which.upper()}* = {sc:g}", res, f"C{i}")
                summ[f"{which}_{sc:g}"] = _summary(res)
            figs[f"fig12_{which}"] = P.sweep_figure(
                curves, (), f"Fig. 12: {which.upper()} scaled, 200 Nm, That = 0.25, Ze = 12",
                coordinates=(0,), train="A", backlash=BACKLASH)
        return figs, summ
    raise AssertionError(name)


def _point_figure(runs, j, title):
    """One row per model: q_j/b_j over one revolution (with the backlash boundaries
    where the motion reaches them), the spectrum of q_j (um, up to 3.5 x the higher
    mesh frequency) and F_j (kN)."""
    import matplotlib.pyplot as plt
    from .plotting import legend_outside, spectrum_limit_hz

    fig, ax = plt.subplots(len(runs), 3, figsize=(13, 3.4 * len(runs)), constrained_layout=True,
                           squeeze=False)
    for row, (model, rpm, t, q, f, s) in zip(ax, runs):
        b = float(s.half_backlash[j])
        show = t <= 60.0 / rpm               # one revolution = 12 ripple periods at Ze = 12
        row[0].plot(t[show] * 1e3, q[show, j] / b, lw=0.7)
        lo = float(np.min(q[show, j] / b))
        drawn = False
        for y in (-1, 1):
            if y >= lo - 0.1:                # the coast boundary only when it is reached
                row[0].axhline(y, color="k", ls="--", lw=0.7,
                               label="_nolegend_" if drawn else "backlash (q = +-b)")
                drawn = True
        row[0].set_ylabel(f"{model.upper()}: q{j + 1}/b{j + 1}")
        row[0].set_xlabel("t (ms)")
        legend_outside(row[0])
        fr, a = spectrum(q[:, j], t[1] - t[0])
        fm = np.asarray(s.mesh_orders, float) * rpm / 60.0
        row[1].plot(fr / 1e3, a * 1e6, lw=0.8, color="C2")
        row[1].set_xlim(0, spectrum_limit_hz(fr, a, fm) / 1e3)
        for k, fk in enumerate(fm):
            row[1].text(fk / 1e3, 1.01, f"fm{k + 1}", transform=row[1].get_xaxis_transform(), ha="center",
                        va="bottom", fontsize=7, color="0.3")
            row[1].axvline(fk / 1e3, color="0.5", ls=":", lw=0.7, label=f"fm{k + 1}")
        row[1].set_xlabel("frequency (kHz)")
        row[1].set_ylabel(f"|q{j + 1}| (um)")
        row[2].plot(t[show] * 1e3, f[show, j] / 1e3, lw=0.7, color="C1")
        row[2].set_xlabel("t (ms)")
        row[2].set_ylabel(f"F{j + 1} (kN)")
    fig.suptitle(title)
    return fig


def _long_period_figure(t, q, f, s, rpm, tau_f_revs):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(10, 8), constrained_layout=True)
    ax[0].plot(t * 1e3, q[:, 0] * 1e6, lw=0.5)
    ax[0].set_ylabel("q1 (um)")
    ax[0].set_xlabel("t (ms)")
    ax[1].plot(t * 1e3, f[:, 0] / 1e3, lw=0.5, color="C1")
    ax[1].set_ylabel("F1 (kN)")
    ax[1].set_xlabel("t (ms)")
    fr, a = spectrum(q[:, 0], t[1] - t[0])
    ax[2].plot(fr / 1e3, a * 1e6, lw=0.7, color="C2")
    ax[2].set_xlim(0, 4)
    ax[2].set_xlabel("frequency (kHz)")
    ax[2].set_ylabel("|q1| (um)")
    fig.suptitle(f"Fig. 10: long-period motion, Ze = 8, {rpm:g} rpm; tau_f = {tau_f_revs:g} rev"
                 f" = {tau_f_revs * 8:g} ripple periods")
    return fig
