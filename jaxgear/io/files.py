"""Output folders: the one check that a path is, or can be made, a writable folder.

Every command with ``--out`` and the study report's ``out_dir`` check their folder
before any work, so that a bad one costs nothing and writes nothing.
"""

from __future__ import annotations

import os
from pathlib import Path

from .._errors import ParameterError


def check_out_dir(path, label: str | None = None) -> None:
    """Raise ParameterError unless ``path`` is, or can be made, a writable folder.

    Called before the computation (by :func:`jaxgear.cli.main` for every command with
    ``--out``, and again by each command), so that a bad ``--out`` costs nothing and
    writes nothing. ``None`` (no folder asked for) passes.

    Args:
        path: the folder.
        label: how messages name it, e.g. ``"out_dir = 'x'"``; default ``"--out PATH"``.
    """
    if path is None:
        return
    label = f"--out {path}" if label is None else label
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ParameterError(f"{label}: exists and is not a directory")
    q = p
    while not q.exists():                       # the first existing ancestor
        if q.parent == q:
            break
        q = q.parent
    if q.exists() and not q.is_dir():
        raise ParameterError(f"{label}: {q} is a file, so the directory cannot be made")
    if q.exists() and not os.access(q, os.W_OK | os.X_OK):
        raise ParameterError(f"{label}: {q} is not writable")


__all__ = ["check_out_dir"]
