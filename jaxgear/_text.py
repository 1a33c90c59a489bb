"""Small text helpers shared by every layer: the "did you mean" hint of an unknown name.

Base layer: imports the standard library only, so that the model, the file readers and
the study spec word a misspelt name alike.
"""

from __future__ import annotations

import difflib

#: How alike a known name must be to the one given to be offered (difflib's ratio, 0..1).
CLOSENESS = 0.6


def close_names(name, known, n: int = 1) -> list[str]:
    """The at most ``n`` names of ``known`` closest to ``name``, closest first (those with
    difflib's similarity ratio >= :data:`CLOSENESS`); empty when none is close."""
    return difflib.get_close_matches(str(name), [str(k) for k in known], n=n, cutoff=CLOSENESS)


def did_you_mean(name, known, *, n: int = 1, quote: bool = False, otherwise=()) -> str:
    """``"did you mean X?"`` (or ``"did you mean X, Y?"``) naming the names of ``known``
    closest to ``name`` (:func:`close_names`), or those of ``otherwise`` when none is close;
    ``""`` when there is nothing to offer. ``quote`` writes each name as ``repr`` (``'X'``).
    The caller places it: ``f"unknown key {k}; {hint}"``."""
    names = close_names(name, known, n) or list(otherwise)
    if not names:
        return ""
    return "did you mean " + ", ".join(repr(x) if quote else str(x) for x in names) + "?"


__all__ = ["CLOSENESS", "close_names", "did_you_mean"]
