"""The paper's figure runner: its studies (Figs. 2-12, and the transients of Figs. 13-15) as
data, and the runs that redraw them.

Each study lists its cases (train, torque, ripple, order, inertia scaling, model); a
:class:`FigureRunner` runs their up/down sweeps with continuation, caches them (so that
``reproduce all``, one runner for every figure, runs each distinct case once) and hands
the numbers to the drawing functions (:mod:`jaxgear.plotting`,
:mod:`jaxgear.plotting.paper`): :meth:`FigureRunner.run_figure` returns matplotlib
figures plus a summary of the numbers worth quoting. The module functions
:func:`run_case` and :func:`run_figure` run through one default runner per process.
"""

from __future__ import annotations

import equinox as eqx
import numpy as np

from ._errors import ParameterError
from .analysis.metrics import MOTION_NAMES
from .model.equations import make_model
from .analysis.modes import modes
from .analysis.sweep import choose_windows, coexistence, record_steady, sweep_continuation
from .analysis.spectrum_lines import spectrum
from .model.graph import as_train
from .model.presets import INERTIAS, STEADY_FIGURES, TRANSIENT_FIGURES, paper_train

#: The steady-state figures (:data:`jaxgear.model.presets.STEADY_FIGURES`).
FIGURE_NAMES = STEADY_FIGURES
#: The drive-regen transients of Sec. 4 (3-DOF model, transient damping): Figs. 13 and 14
#: draw one run, Fig. 15 scans the reversal instant.
TRANSIENT_FIGURE_NAMES = TRANSIENT_FIGURES

#: Fig. 13/14 case (Sec. 4): train A, 200 / -200 N m, That = 0, 9000 rpm.
FIG13 = dict(rpm=9000.0, torque=200.0, regen_torque=-200.0, ripple=0.0, t_star=0.05, duration=0.45)
#: Fig. 15 case: 6800 rpm, That = 0.3, from the upper branch. The branch reached on
#: the regen side depends on the phase of t*; the reproduction tries t* = 0.05 s plus
#: k/8 of a ripple period, k = 0..7, and draws the first that lands on the lower
#: branch (the paper's outcome); the JSON lists every phase tried.
FIG15 = dict(rpm=6800.0, torque=200.0, regen_torque=-200.0, ripple=0.3, t_star=0.05, duration=0.65,
             phases=8)

BACKLASH = "exact"          # the backlash law of every study here (make_model's default)


def case_system(train="A", torque=200.0, ripple=0.3, ze=12.0, i1_scale=1.0, i23_scale=1.0):
    """The paper's system for one case of a study (steady damping)."""
    s = paper_train(train, torque, ripple=ripple, ze=ze)
    if i1_scale != 1.0 or i23_scale != 1.0:
        s = eqx.tree_at(lambda s: (s.I1, s.I23), s,
                        (INERTIAS["I1"] * i1_scale, INERTIAS["I23"] * i23_scale))
    return s


def resonance_marks(system, ze, rpm_range, mesh=True):
    """(rpm, "fe = fn1") of the ripple and mesh orders meeting the modes in ``rpm_range``; the
    meshes named as in the plots (:func:`jaxgear.plotting.mesh_marks`: fm1, fm2 for the
    paper's m1, m2; meshes of one order, as in a planetary stage, once, by their names)."""
    from .plotting import mesh_marks, resonance_speeds  # lazy: matplotlib

    f = np.asarray(modes(system).frequencies_hz)
    orders = {"fe": float(ze)}
    if mesh:
        orders.update({lab: o for o, lab in mesh_marks(system.mesh_orders, as_train(system).mesh_names)})
    return resonance_speeds(f, orders, rpm_range)


_resonances = resonance_marks          # the old private name (jaxgear.cli.app imported it)


def transient_system(case):
    """The paper's train A with its transient damping (Sec. 4) for a transient case
    (:data:`FIG13`, :data:`FIG15`): torque (N m) and ripple That of ``case``."""
    from .analysis.transient import with_ripple  # lazy: diffrax

    return with_ripple(paper_train("A", case["torque"], damping="transient"), case["ripple"])


def _curves(label, result, color, marks=("^", "v")):
    from .plotting import updown_style  # lazy: matplotlib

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


class FigureRunner:
    """Runs the paper's figure studies and owns the cache of their runs.

    One runner for a set of figures runs each distinct case (model, speed grid, window
    cap, case parameters) once, and the transient of Figs. 13 and 14 once: ``jaxgear
    reproduce all`` makes one and draws every figure through it. The module functions
    :func:`run_case` and :func:`run_figure` use one default runner per process
    (:data:`DEFAULT_RUNNER`).
    """

    def __init__(self):
        self._sweeps: dict = {}
        self._fig13 = None

    def clear(self) -> None:
        """Forget every cached run."""
        self._sweeps.clear()
        self._fig13 = None

    def run_case(self, model="nti", rpm=(4000.0, 20000.0, 100.0), progress=None, max_measure_revs=8.0,
                 **case):
        """Up and down sweeps of one case, cached by this runner. Returns (system, model, SweepResult).

        ``max_measure_revs`` caps the measuring window (see :func:`jaxgear.choose_windows`);
        the studies of the ripple order (Figs. 7-10) raise it to 24 so that the window is
        the whole fundamental period tau_f = 20.5 rev of their long-period motions.
        """
        key = (model, tuple(rpm), max_measure_revs, tuple(sorted(case.items())))
        if key not in self._sweeps:
            system = case_system(**case)
            m = make_model(model, BACKLASH)
            grid = np.arange(rpm[0], rpm[1] + 0.5 * rpm[2], rpm[2])
            windows = choose_windows(system, grid, max_measure_revs=max_measure_revs)
            result = sweep_continuation(system, m, grid, direction="both", windows=windows, progress=progress)
            self._sweeps[key] = (system, m, result)
        return self._sweeps[key]

    def run_figure(self, name: str, progress=None):
        """Run the study behind the paper's figure ``name`` (its sweeps through this runner's
        cache); returns (figures, summary).

        ``figures`` maps a file stem to a matplotlib Figure; ``summary`` holds the numbers
        (coexistence ranges, speeds with impacts) that the figure shows.
        """
        from .plotting import paper as D  # lazy: matplotlib
        from . import plotting as P  # lazy: matplotlib

        run_case = self.run_case

        if name in TRANSIENT_FIGURE_NAMES:
            return self.run_transient_figure(name, progress)
        if name not in FIGURE_NAMES:
            raise ValueError(f"figure = {name!r}: choose one of {', '.join(FIGURE_NAMES + TRANSIENT_FIGURE_NAMES)}"
                             " or all")
        rng = (4000.0, 20000.0)
        if name == "fig2":
            s, _, nti = run_case("nti", progress=progress)
            _, _, ntv = run_case("ntv", progress=progress)
            fig = P.sweep_figure(_curves("NTI", nti, "C0") + _curves("NTV", ntv, "C3", ("<", ">")),
                                 resonance_marks(s, 12, rng),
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
            figs[name] = D.point_figure(out, j, f"Fig. {name[3:]}: upper branch at {out[0][1]:g} rpm, the grid"
                                                " speed nearest the paper's point A (6150 rpm)")
            return figs, summ
        if name == "fig5":
            curves, summ = [], {}
            for i, r in enumerate((0.0, 0.1, 0.2, 0.3)):
                s, _, res = run_case("nti", torque=70.0, ripple=r, progress=progress)
                curves += _curves(f"That = {r:g}", res, f"C{i}")
                summ[f"ripple_{r:g}"] = _summary(res)
            return {"fig5": P.sweep_figure(curves, resonance_marks(s, 12, rng),
                                           "Fig. 5: train A, 70 Nm, Ze = 12", train="A", backlash=BACKLASH)}, summ
        if name == "fig6":
            curves, summ = [], {}
            for i, tq in enumerate((70.0, 200.0)):
                s, _, res = run_case("nti", torque=tq, ripple=0.25, progress=progress)
                curves += _curves(f"{tq:g} Nm", res, f"C{i}")
                summ[f"torque_{tq:g}"] = _summary(res)
            return {"fig6": P.sweep_figure(curves, resonance_marks(s, 12, rng),
                                           "Fig. 6: train A, That = 0.25, Ze = 12", train="A", backlash=BACKLASH)}, summ
        if name in ("fig7", "fig8"):
            ripple = 0.1 if name == "fig7" else 0.3
            curves, summ, res_lines = [], {}, []
            for i, ze in enumerate((8.0, 15.0, 36.0)):
                s, _, res = run_case("nti", ripple=ripple, ze=ze, rpm=(2000.0, 20000.0, 100.0), max_measure_revs=24.0,
                                     progress=progress)
                curves += _curves(f"Ze = {ze:g}", res, f"C{i}")
                summ[f"ze_{ze:g}"] = _summary(res)
            res_lines = resonance_marks(s, 1e9, (2000.0, 20000.0))  # mesh-order resonances only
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
            fig = D.long_period_figure(t[0], q[0], f[0], s, rpm[0], tau_f_revs)
            return {"fig10": fig}, {"rpm": float(rpm[0]), "tau_f_revs": tau_f_revs,
                                    "tau_f_ripple_periods": tau_f_revs * 8.0}
        if name == "fig11":
            curves, summ = [], {}
            for i, train in enumerate("ABC"):
                s, _, res = run_case("nti", train=train, progress=progress)
                curves += _curves(f"train {train}", res, f"C{i}")
                summ[train] = _summary(res)
            return {"fig11": P.sweep_figure(curves, resonance_marks(s, 12, rng),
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

    def fig13_result(self):
        """The drive-regen reversal of Figs. 13 and 14 (:data:`FIG13`), run once by this runner."""
        from .analysis.transient import reversal, run_transient  # lazy: diffrax

        if self._fig13 is None:
            c = FIG13
            scen = reversal(c["torque"], c["regen_torque"], c["t_star"])
            self._fig13 = run_transient(transient_system(c), make_model("3dof"), c["rpm"], scen, c["duration"])
        return self._fig13

    def fig15_result(self, progress=None):
        """Fig. 15's reversal from the upper branch (:data:`FIG15`): the first reversal
        instant that lands on the lower branch. Returns (result, metrics, start, tried)."""
        from .analysis.transient import scan_reversal_phase, steady_start  # lazy: diffrax

        c = FIG15
        system, model = transient_system(c), make_model("3dof")
        start = steady_start(system, model, c["rpm"], "upper")
        scan = scan_reversal_phase(system, model, c["rpm"], (c["torque"], c["regen_torque"]), c["t_star"],
                                   c["duration"], start=start, phases=c["phases"], progress=progress)
        tried = [{"t_star_s": ts, "motion_after": m["motion_after"]} for ts, _, m in scan]
        ts, res, m = scan[-1]
        if m["motion_after"] != ["NI", "NI"]:
            raise ParameterError(
                f"fig15: no t* among {[round(d['t_star_s'], 7) for d in tried]} s settled on the lower branch")
        return res, m, start, tried

    def run_transient_figure(self, name: str, progress=None):
        """Compute Fig. 13, 14 or 15 of the paper: ``({stem: Figure}, summary dict)``.

        fig13: q1/b1, q2/b2 with the backlash boundaries and the t* line, and xi;
        fig14: the mesh forces; fig15: q1, q2 and their spectrograms at 6800 rpm, That =
        0.3, from the upper (impacting) branch. ``progress(done, total)`` is called after
        each reversal instant tried for fig15.
        """
        from ._plot_transient import displacement_figure, force_figure, spectrogram_figure  # lazy: matplotlib
        from .analysis.transient import JSON_KEYS, transient_metrics  # lazy: diffrax

        if name not in TRANSIENT_FIGURE_NAMES:
            raise ParameterError(f"figure = {name!r}: choose one of {', '.join(TRANSIENT_FIGURE_NAMES)}")
        if name in ("fig13", "fig14"):
            res = self.fig13_result()
            m = transient_metrics(res)
            title = ("Fig. 13" if name == "fig13" else "Fig. 14") + \
                ": train A, 200 / -200 N m, That = 0, 9000 rpm"
            fig = displacement_figure(res, title) if name == "fig13" else force_figure(res, title)
            return {name: fig}, {k: m[k] for k in JSON_KEYS}
        res, m, start, tried = self.fig15_result(progress)
        ts = float(res.scenario.times[0])
        fig = spectrogram_figure(res, f"Fig. 15: train A, 200 / -200 N m, That = 0.3, 6800 rpm, from the upper"
                                      f" branch (kick {start.kick:g} m/s), t* = {ts:.7f} s")
        summary = {k: m[k] for k in JSON_KEYS}
        summary.update({"t_star_s": ts, "start_kick_m_s": start.kick, "phases_tried": tried})
        return {name: fig}, summary


#: The runner of the module functions :func:`run_case` and :func:`run_figure`.
DEFAULT_RUNNER = FigureRunner()


def run_case(model="nti", rpm=(4000.0, 20000.0, 100.0), progress=None, max_measure_revs=8.0, **case):
    """:meth:`FigureRunner.run_case` of :data:`DEFAULT_RUNNER`: up and down sweeps of one
    case, cached per process. Returns (system, model, SweepResult)."""
    return DEFAULT_RUNNER.run_case(model, rpm, progress, max_measure_revs, **case)


def run_figure(name: str, progress=None):
    """:meth:`FigureRunner.run_figure` of :data:`DEFAULT_RUNNER`: run the study behind the
    paper's figure ``name``; returns (figures, summary)."""
    return DEFAULT_RUNNER.run_figure(name, progress)
