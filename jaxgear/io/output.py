"""Writing results: all-or-nothing file output, CSV tables and figures.

Nothing here runs the numerics; it turns finished results into files.
"""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import signal
import tempfile
import threading
from pathlib import Path

import numpy as np

from ..analysis.spectrum_lines import spectrum  # noqa: F401  (numerics: imported back, its old path)
from ..model.graph import mesh_labels


def csv_bytes(columns: dict) -> bytes:
    """CSV text of equal-length columns {header: values}.

    Numeric columns are written with 10 significant digits (``%.10g``); a column of
    strings (e.g. the motion types NI/SSI/DSI) is written as its text, which must hold
    no comma, quote or line break.
    """
    names = list(columns)
    cells, length = [], None
    for n in names:
        v = np.asarray(columns[n])
        if v.ndim != 1:
            raise ValueError(f"csv column {n!r}: need one value per row, got shape {v.shape}")
        if length is None:
            length = v.size
        elif v.size != length:
            raise ValueError(f"csv column {n!r} has {v.size} rows, the first column {length}")
        if v.dtype.kind in "US":
            text = [str(x) for x in v.tolist()]
            if any(c in x for x in text for c in ',"\n\r'):
                raise ValueError(f"csv column {n!r}: text with a comma, quote or line break")
            cells.append(text)
        else:
            cells.append(np.char.mod("%.10g", v.astype(float)).tolist())
    rows = [",".join(names)] + [",".join(r) for r in zip(*cells)]
    return ("\n".join(rows) + "\n").encode()


def npz_bytes(arrays: dict) -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, **{k: np.asarray(v) for k, v in arrays.items()})
    return buf.getvalue()


def figure_bytes(fig) -> bytes:
    """PNG bytes of a matplotlib figure (the figure is closed)."""
    import matplotlib.pyplot as plt  # lazy: matplotlib

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


#: Held while :func:`write_all` writes a set of files: an interrupted command line waits
#: for it (briefly) before it exits, so that no half-written set or temporary folder is left.
WRITING = threading.Lock()


def write_all(out_dir, files: dict) -> list[str]:
    """Write {name: bytes} into ``out_dir`` all at once; returns the written paths.

    A new ``out_dir`` is first written complete as a temporary folder beside it
    (``.NAME.jaxgear-*``) and renamed into place; into an existing ``out_dir`` the files
    are written to a temporary folder inside it, then moved. A failure leaves no
    half-written set and no temporary folder. A new folder gets the mode ``mkdir`` gives
    under the process's umask (0755 under the usual 022). Ctrl-C is held back while the
    files are moved (it takes effect right after), and the command line's interrupt waits on
    :data:`WRITING`.
    """
    out = Path(out_dir)
    with WRITING, _sigint_held():
        if not out.exists():
            out.parent.mkdir(parents=True, exist_ok=True)
            tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.jaxgear-", dir=out.parent))
            try:
                # mkdtemp makes it 0700; the folder it becomes gets the mode of any new folder
                os.chmod(tmp, 0o777 & ~current_umask())
                for name, data in files.items():
                    (tmp / name).write_bytes(data)
                os.rename(tmp, out)           # atomic; fails if out appeared meanwhile
                return [str(out / name) for name in files]
            except OSError:
                if not out.is_dir():
                    raise
            finally:
                shutil.rmtree(tmp, ignore_errors=True)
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


def current_umask() -> int:
    """The process's file-mode creation mask: read from /proc on Linux, else set and
    restored at once (os.umask has no read-only form)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def _sigint_held():
    """Defer SIGINT in the main thread until the block ends (no-op elsewhere)."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def history_columns(history, states=None) -> dict:
    """CSV columns of a :class:`jaxgear.TimeHistory` (SI units).

    Meshes by the labels of :func:`jaxgear.model.graph.mesh_labels` (their names in
    ``history.names``): meshes named m1, m2, ... keep the paper's ``q1_m`` deflection,
    ``q1dot_m_s``, ``rel1_m`` (q_j - e_j), ``F1_n`` force, ``state1`` (+1 drive, 0
    backlash, -1 coast; when ``states`` is given); other names give ``q_NAME_m``,
    ``qdot_NAME_m_s``, ``rel_NAME_m``, ``F_NAME_n``, ``state_NAME``. Shafts:
    ``xi_rad`` / ``xidot_rad_s`` and ``T_driveline_nm`` for the paper's driveline, else
    ``twist_NAME_rad``, ``twistdot_NAME_rad_s`` and ``T_NAME_nm``. A coupled train's
    bearing forces (rows ``bearing.NAME.x`` ...): ``F_NAME_x_n`` (N, on the housing).
    """
    m = np.shape(history.half_backlash)[0]
    q, qd = np.asarray(history.q), np.asarray(history.qd)
    cols = {"t_s": np.asarray(history.t)}
    names = list(history.names) if history.names else [f"shaft{i + 1}" for i in range(q.shape[1] - m)]
    shafts = names[m:] if history.names else names
    # a coupled train's rows after its meshes and driveline (those with no rate) are its
    # bearings' forces (N): "bearing.NAME.x" is written as F_NAME_x_n
    n_rates = qd.shape[1] - m
    forces = [(i, n) for i, n in enumerate(shafts) if i >= n_rates]
    shafts = shafts[:n_rates]
    meshes = names[:m] if history.names else [f"m{j + 1}" for j in range(m)]

    def label(symbol):
        return mesh_labels(meshes, symbol)

    paper = label("q")[0] == "q1" if m else True
    rate = [f"{x}dot" for x in label("q")] if paper else list(label("qdot"))

    def shaft_key(name, kind):
        if name == "driveline":
            return {"twist": "xi_rad", "rate": "xidot_rad_s"}[kind]
        return {"twist": f"twist_{name}_rad", "rate": f"twistdot_{name}_rad_s"}[kind]

    for j, key in enumerate(label("q")):
        cols[f"{key}_m"] = q[:, j]
    for i, name in enumerate(shafts):
        cols[shaft_key(name, "twist")] = q[:, m + i]
    for j, key in enumerate(rate):
        cols[f"{key}_m_s"] = qd[:, j]
    for i, name in enumerate(shafts):
        cols[shaft_key(name, "rate")] = qd[:, m + i]
    for i, name in forces:
        cols[f"F_{name.split('.', 1)[-1].replace('.', '_')}_n"] = q[:, m + i]
    rel, force = np.asarray(history.relative), np.asarray(history.force)
    for j, key in enumerate(label("rel")):
        cols[f"{key}_m"] = rel[:, j]
    for j, key in enumerate(label("F")):
        cols[f"{key}_n"] = force[:, j]
    if history.shaft_torque is not None:
        tau = np.asarray(history.shaft_torque)
        for i, name in enumerate(shafts):
            cols[f"T_{name}_nm"] = tau[:, i]
    if states is not None:
        for j, key in enumerate(label("state")):
            cols[key] = np.asarray(states)[:, j]
    return cols
