"""Figures in the paper's style. Each function takes finished results, returns a Figure."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .output import spectrum  # noqa: E402


def time_history_figure(history, title: str = "", start: float | None = None):
    """q_j/b_j with the backlash boundaries, mesh forces, and the spectrum of q1.

    Args:
        history: a :class:`jaxgear.TimeHistory` (2 or 3 DOF).
        start: the spectrum uses t >= start (s); default the second half.
    """
    t = np.asarray(history.t)
    q = np.asarray(history.q)
    f = np.asarray(history.force)
    b = np.asarray(history.half_backlash)
    if start is None:
        start = t[0] + 0.5 * (t[-1] - t[0])
    fig, ax = plt.subplots(3, 2, figsize=(11, 8), constrained_layout=True)
    for j in range(2):
        a = ax[0, j]
        a.plot(t, q[:, j] / b[j], lw=0.6)
        for y in (-1, 1):
            a.axhline(y, color="k", ls="--", lw=0.8)
        a.set_ylabel(f"q{j + 1} / b{j + 1}")
        a.set_xlabel("t (s)")
        a = ax[1, j]
        a.plot(t, f[:, j] / 1e3, lw=0.6, color="C1")
        a.axhline(np.asarray(history.mean_force)[j] / 1e3, color="k", ls=":", lw=0.8)
        a.set_ylabel(f"F{j + 1} (kN)")
        a.set_xlabel("t (s)")
        m = t >= start
        fr, amp = spectrum(q[m, j], t[1] - t[0])
        a = ax[2, j]
        a.plot(fr / 1e3, amp * 1e6, lw=0.7, color="C2")
        a.set_xlim(0, min(fr[-1], 25e3) / 1e3)
        a.set_xlabel("frequency (kHz)")
        a.set_ylabel(f"|q{j + 1}| (um)")
    if title:
        fig.suptitle(title)
    return fig


def resonance_speeds(frequencies_hz, orders: dict, rpm_range):
    """Speeds (rev/min) where an excitation order meets a natural frequency.

    ``orders`` maps a label (``"fe"``, ``"fm1"``) to an order per revolution; returns
    a list of (rpm, "fe = fn1") within ``rpm_range``.
    """
    lo, hi = rpm_range
    out = []
    for name, order in orders.items():
        for i, f in enumerate(np.asarray(frequencies_hz)):
            r = 60.0 * f / order
            if lo <= r <= hi:
                out.append((r, f"{name} = fn{i + 1}"))
    return out


def sweep_figure(curves, resonances=(), title: str = "", coordinates=(0, 1)):
    """Forced-response curves in the style of the paper's Fig. 2: rms q_j against speed.

    Args:
        curves: list of (label, Branch, matplotlib style dict); a Branch's ``rms`` is
            in m and is drawn in um against krpm.
        resonances: (rpm, label) pairs drawn as dashed vertical lines.
        coordinates: which rms columns to draw (0: q1, 1: q2).
    """
    fig, axes = plt.subplots(len(coordinates), 1, figsize=(8, 3.2 * len(coordinates)),
                             sharex=True, constrained_layout=True, squeeze=False)
    for a, j in zip(axes[:, 0], coordinates):
        for label, br, style in curves:
            a.plot(br.rpm / 1e3, br.rms[:, j] * 1e6, label=label, **style)
        ymax = a.get_ylim()[1]
        for r, lab in resonances:
            a.axvline(r / 1e3, color="0.4", ls="--", lw=0.7)
            a.text(r / 1e3, ymax * 0.97, lab, rotation=90, va="top", ha="right", fontsize=7,
                   color="0.3")
        a.set_ylabel(f"q{j + 1} rms (um)")
        a.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("input speed (krpm)")
    axes[0, 0].legend(fontsize=8, loc="upper right")
    if title:
        fig.suptitle(title)
    return fig


def updown_style(color="C0", marker_up="^", marker_down="v"):
    """Line styles for an up sweep and a down sweep of one case."""
    return ({"color": color, "lw": 1.0, "marker": marker_up, "ms": 3, "markevery": 4},
            {"color": color, "lw": 1.0, "ls": ":", "marker": marker_down, "ms": 3, "markevery": 4})


def waterfall_figure(rpm, freqs_hz, amps, title="", marks=()):
    """Spectra of q1 over speed as an image (speed vs frequency, colour = amplitude um)."""
    fig, ax = plt.subplots(figsize=(8, 4), constrained_layout=True)
    extent = [freqs_hz[0] / 1e3, freqs_hz[-1] / 1e3, rpm[0] / 1e3, rpm[-1] / 1e3]
    im = ax.imshow(np.asarray(amps) * 1e6, aspect="auto", origin="lower", extent=extent,
                   cmap="viridis", interpolation="nearest")
    for f, lab in marks:
        ax.axvline(f / 1e3, color="w", ls="--", lw=0.6)
    fig.colorbar(im, ax=ax, label="|q1| (um)")
    ax.set_xlabel("frequency (kHz)")
    ax.set_ylabel("input speed (krpm)")
    if title:
        ax.set_title(title)
    return fig
