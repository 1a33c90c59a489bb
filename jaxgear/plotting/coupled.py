"""Figures of the coupled lateral-torsional-axial model (docs/coupled.md): mode shapes
drawn along the shafts and the Campbell diagram with its forward and backward whirls."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

_KIND_COLOURS = {"lateral": "C0", "tilt": "C1", "torsional": "C2", "axial": "C3"}


def coupled_mode_shapes_figure(modes, train, count: int = 9, title: str = ""):
    """The first ``count`` modes along the shafts: per shaft and node, the amplitude of
    the lateral displacement sqrt(|x|^2 + |y|^2), the axial |z| and the torsional
    displacement at the shaft's largest base radius r_b |phi| (all m, each mode scaled to
    a largest of 1); one panel per mode, the shafts side by side along their axes.

    Args:
        modes: :class:`jaxgear.analysis.coupled_modes.CoupledModes`.
        train: the :class:`jaxgear.model.coupled.CoupledTrain` they belong to.
    """
    n = min(count, len(modes.frequencies_hz))
    ncols = min(n, 3)
    nrows = int(np.ceil(n / ncols)) if n else 1
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols, 2.8 * nrows), squeeze=False,
                             constrained_layout=True)
    shapes = np.asarray(modes.shapes)
    radius = {r.name: max([float(b.base_radius) for b in train.bodies
                           if getattr(b, "base_radius", None) is not None and b.rotor == r.name] or [0.01])
              for r in train.rotors}
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    for i, ax in enumerate(axes.flat[:n]):
        v = shapes[:, i].reshape(-1, 6)
        parts, gap, x0 = [], 0.0, 0.0
        for r in train.rotors:
            z = np.asarray(train.positions_z(r.name), float)
            o = train.node_offset(r.name, 0) // 6
            u = v[o:o + r.n_nodes]
            parts.append((r.name, x0 + z - z[0], np.hypot(np.abs(u[:, 0]), np.abs(u[:, 1])), np.abs(u[:, 2]),
                          radius[r.name] * np.abs(u[:, 5])))
            gap = 0.15 * (z[-1] - z[0]) + 1e-3
            x0 += z[-1] - z[0] + gap
        big = max(max(p[2].max(), p[3].max(), p[4].max()) for p in parts) or 1.0
        for j, (name, x, lat, ax_, tor) in enumerate(parts):
            ax.plot(x, lat / big, "-o", color="C0", ms=3, label="lateral" if j == 0 else None)
            ax.plot(x, ax_ / big, "-s", color="C3", ms=3, label="axial" if j == 0 else None)
            ax.plot(x, tor / big, "-^", color="C2", ms=3, label="torsional x r_b" if j == 0 else None)
            ax.text(x.mean(), -0.12, name, ha="center", va="top", fontsize=7)
        ax.set_ylim(-0.25, 1.15)
        ax.set_yticks([0, 0.5, 1])
        ax.set_xticks([])
        w = modes.whirl[i]
        ax.set_title(f"mode {i + 1}: {float(modes.frequencies_hz[i]):.1f} Hz, {modes.kinds[i]}"
                     + (f", {w}" if w else ""), fontsize=9)
        if i == 0:
            ax.legend(fontsize=7, loc="upper right")
    fig.suptitle(title or "mode shapes along the shafts (amplitude, largest = 1)", fontsize=10)
    return fig


def coupled_campbell_figure(result, title: str = ""):
    """Campbell diagram of a coupled train: branches coloured by kind, forward whirl as
    up-triangles and backward as down-triangles, the order lines dashed, crossings ringed.

    Args:
        result: :class:`jaxgear.analysis.coupled_campbell.CoupledCampbell`.
    """
    fig, ax = plt.subplots(figsize=(8.5, 5.5), constrained_layout=True)
    rpm = result.rpm
    f = result.frequencies_hz
    kinds = np.asarray(result.kinds)
    whirl = np.asarray(result.whirl)
    for b in range(f.shape[1]):
        ax.plot(rpm, f[:, b], color="0.75", lw=0.8, zorder=1)
    for kind, colour in _KIND_COLOURS.items():
        for w, marker in (("forward", "^"), ("backward", "v"), ("", "o")):
            sel = (kinds == kind) & (whirl == w)
            if sel.any():
                rr = np.broadcast_to(rpm[:, None], f.shape)[sel]
                ax.scatter(rr, f[sel], s=9, marker=marker, color=colour, zorder=2,
                           label=f"{kind}{', ' + w if w else ''}")
    top = float(np.nanmax(f)) * 1.05
    for k, o in enumerate(result.orders):
        line = o.order * rpm / 60.0
        ax.plot(rpm, line, "--", lw=0.9, color=f"C{4 + k % 6}", zorder=1)
        end = min(len(rpm) - 1, int(np.searchsorted(line, top)))
        ax.annotate(o.label, (rpm[end], min(line[end], top)), fontsize=7, color=f"C{4 + k % 6}",
                    ha="right", va="bottom")
    for c in result.crossings:
        ax.scatter([c.rpm], [c.frequency_hz], s=40, facecolors="none", edgecolors="k", zorder=3)
    ax.set_xlim(rpm[0], rpm[-1])
    ax.set_ylim(0, top)
    ax.set_xlabel("motor speed (rpm)")
    ax.set_ylabel("frequency (Hz)")
    ax.set_title(title or f"Campbell diagram, coupled model: {result.name}", fontsize=10)
    ax.legend(fontsize=7, ncol=2, loc="upper left")
    return fig


def _bearing_panels(n: int, height: float):
    """A figure with one panel per bearing (three per row, shared x), the spare panels hidden."""
    ncols = min(n, 3)
    nrows = int(np.ceil(n / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.6 * ncols, height * nrows), squeeze=False,
                             constrained_layout=True, sharex=True)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, axes


def _finish_bearing_panel(ax, name: str, top: float, ylabel: str, loc: str):
    """A bearing's panel on a log scale four decades under its largest value ``top``."""
    ax.set_ylim(top * 1e-4, top * 2.0)
    ax.set_title(f"bearing {name}", fontsize=9)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=6, loc=loc)


def _finish_bearing_figure(fig, axes, xlabel: str, title: str):
    for ax in axes[-1]:
        ax.set_xlabel(xlabel)
    fig.suptitle(title, fontsize=10)
    return fig


def bearing_force_figure(response, title: str = ""):
    """The bearing-force order map over speed: one panel per bearing, the rms of its
    radial force sqrt(rms_x^2 + rms_y^2) and axial rms (thick), and the radial amplitude
    of each excitation order (thin, labelled by source and order), on a log scale (N).

    Args:
        response: :class:`jaxgear.analysis.coupled_response.CoupledResponse`.
    """
    rpm = np.asarray(response.rpm)
    amp = np.abs(np.asarray(response.bearing[..., :3]))              # (S, H, B, 3)
    rms = np.asarray(response.bearing_force_rms())                    # (S, B, 3)
    orders = np.asarray(response.orders)
    n = len(response.bearings)
    fig, axes = _bearing_panels(n, 3.2)
    for i, ax in enumerate(axes.flat[:n]):
        radial = np.hypot(rms[:, i, 0], rms[:, i, 1])
        ax.semilogy(rpm, np.maximum(radial, 1e-3), color="k", lw=1.8, label="radial rms")
        if np.any(rms[:, i, 2] > 0):
            ax.semilogy(rpm, np.maximum(rms[:, i, 2], 1e-3), color="0.45", lw=1.6, label="axial rms")
        for h, (o, src) in enumerate(zip(orders, response.sources)):
            r = np.hypot(amp[:, h, i, 0], amp[:, h, i, 1])
            if np.max(r) > 1e-3 * max(np.max(radial), 1e-9):
                ax.semilogy(rpm, np.maximum(r, 1e-3), lw=0.8, label=f"{src}, order {o:.4g}")
        top = max(float(np.max(radial)), float(np.max(rms[:, i, 2])), 1e-9)
        _finish_bearing_panel(ax, response.bearings[i], top, "force (N)", "lower right")
    return _finish_bearing_figure(fig, axes, "motor speed (rpm)",
                                  title or "dynamic bearing forces by excitation order (linear, coupled model)")


def bearing_sweep_figure(result, train, title: str = ""):
    """The bearing forces of a nonlinear sweep of a coupled train: per bearing, the rms of
    the radial force sqrt(rms_x^2 + rms_y^2) and of the axial one over speed, up (solid)
    and down (dashed), so that the jumps show where the two branches part (N).

    Args:
        result: :class:`jaxgear.SweepResult` of a :class:`jaxgear.model.coupled.CoupledTrain`.
        train: that train.
    """
    rows = train.bearing_rows()
    names = [b.name for b in train.bearings]
    n = len(names)
    fig, axes = _bearing_panels(n, 3.0)
    for lab, br in result.branches.items():
        f = np.asarray(br.rms)[:, rows].reshape(br.rpm.size, -1, 3)
        style = "--" if lab == "down" else "-"
        for i, ax in enumerate(axes.flat[:n]):
            ax.plot(br.rpm, np.hypot(f[:, i, 0], f[:, i, 1]), style, color="k", lw=1.4, label=f"radial, {lab}")
            if np.any(f[:, i, 2] > 0):
                ax.plot(br.rpm, f[:, i, 2], style, color="C1", lw=1.2, label=f"axial, {lab}")
    for i, ax in enumerate(axes.flat[:n]):
        ax.set_title(f"bearing {names[i]}", fontsize=9)
        ax.set_ylabel("rms force (N)")
        ax.legend(fontsize=6)
    return _finish_bearing_figure(fig, axes, "motor speed (rpm)",
                                  title or "dynamic bearing forces, nonlinear sweep (coupled model)")


def bearing_spectrum_figure(spectrum, title: str = "", max_order: float | None = None):
    """The bearing-force spectra of one steady run of a coupled train: one panel per
    bearing, the amplitude of x, y and z (N, log scale) over the order per motor
    revolution (``f 60 / rpm``, so the ripple order and the mesh orders sit at their
    numbers), up to ``max_order`` (default: the spectrum's end or 100).

    Args:
        spectrum: :class:`jaxgear.analysis.coupled_history.BearingSpectrum`.
    """
    orders = np.asarray(spectrum.orders)
    amp = np.asarray(spectrum.amplitude)
    top_order = min(float(orders[-1]), 100.0) if max_order is None else float(max_order)
    keep = (orders > 0) & (orders <= top_order)
    n = len(spectrum.bearings)
    fig, axes = _bearing_panels(n, 3.0)
    for i, ax in enumerate(axes.flat[:n]):
        top = max(float(np.max(amp[keep, i, :])), 1e-9)
        for d, (axis, colour) in enumerate(zip("xyz", ("C0", "C3", "0.4"))):
            if np.max(amp[keep, i, d]) > 1e-6 * top:
                ax.semilogy(orders[keep], np.maximum(amp[keep, i, d], top * 1e-6), color=colour, lw=0.9,
                            label=f"{axis} (rms {spectrum.rms[i, d]:.3g} N)")
        _finish_bearing_panel(ax, spectrum.bearings[i], top, "amplitude (N)", "upper right")
    return _finish_bearing_figure(fig, axes, "order (per motor revolution)",
                                  title or f"bearing-force spectra at {spectrum.rpm:g} rpm (coupled model)")


def transient_bearing_figure(result, train, title: str = ""):
    """The bearing forces through a drive-regen transient of a coupled train: per bearing,
    the radial force sqrt(x^2 + y^2) and the axial force z on the housing (N) over time,
    with the reversal instants marked.

    Args:
        result: :class:`jaxgear.analysis.transient.TransientResult` of ``train`` (general model).
        train: the :class:`jaxgear.model.coupled.CoupledTrain`.
    """
    from ..analysis.coupled_history import bearing_forces  # lazy: numerics stay free of plots

    h = result.history
    t = np.asarray(h.t)
    f = bearing_forces(h, train)
    names = [b.name for b in train.bearings]
    n = len(names)
    fig, axes = _bearing_panels(n, 2.6)
    for i, ax in enumerate(axes.flat[:n]):
        ax.plot(t, np.hypot(f[:, i, 0], f[:, i, 1]), color="k", lw=0.9, label="radial")
        if np.any(f[:, i, 2] != 0):
            ax.plot(t, f[:, i, 2], color="C1", lw=0.9, label="axial")
        for k, ts in enumerate(result.scenario.times):
            ax.axvline(float(ts), color="C3", ls="--", lw=0.8, label="t* (reversal)" if k == 0 else None)
        ax.set_title(f"bearing {names[i]}", fontsize=9)
        ax.set_ylabel("force (N)")
        ax.legend(fontsize=6, loc="upper right")
    return _finish_bearing_figure(fig, axes, "t (s)", title or "bearing forces through the transient (coupled model)")
