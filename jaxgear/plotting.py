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
