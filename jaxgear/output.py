"""Writing results: all-or-nothing file output, CSV tables, spectra and figures.

Nothing here runs the numerics; it turns finished results into files.
"""

from __future__ import annotations

import io
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np


def spectrum(x, dt):
    """One-sided amplitude spectrum of ``x`` (mean removed, Hann window).

    Returns (frequencies Hz, amplitudes in the unit of x), scaled so that a pure
    sine of amplitude A shows a peak close to A.
    """
    x = np.asarray(x, float)
    x = x - x.mean()
    w = np.hanning(x.size)
    amp = np.abs(np.fft.rfft(x * w)) * 2.0 / w.sum()
    return np.fft.rfftfreq(x.size, dt), amp


def csv_bytes(columns: dict) -> bytes:
    """CSV text of equal-length columns {header: values}."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], float) for n in names])
    buf = io.StringIO()
    np.savetxt(buf, data, delimiter=",", header=",".join(names), comments="", fmt="%.10g")
    return buf.getvalue().encode()


def npz_bytes(arrays: dict) -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, **{k: np.asarray(v) for k, v in arrays.items()})
    return buf.getvalue()


def figure_bytes(fig) -> bytes:
    """PNG bytes of a matplotlib figure (the figure is closed)."""
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def write_all(out_dir, files: dict) -> list[str]:
    """Write {name: bytes} into ``out_dir`` all at once.

    Files are first written to a temporary folder beside ``out_dir`` and then moved,
    so that a failure leaves no half-written set. Returns the written paths.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".jaxgear-", dir=out))
    try:
        for name, data in files.items():
            (tmp / name).write_bytes(data)
        written = []
        for name in files:
            os.replace(tmp / name, out / name)
            written.append(str(out / name))
        return written
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
