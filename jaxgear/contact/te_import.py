"""Mesh excitations from other tools: TE and mesh stiffness curves (CSV) fitted to Fourier series.

A load distribution program (LDP, Helical3D, RomaxDesigner, KISSsoft, ...) reports the
loaded transmission error and the mesh stiffness against the pinion roll angle or the
mesh-cycle fraction. :func:`read_excitation_csv` turns such a table into a
:class:`jaxgear.MeshExcitation` in docs/model.md's convention (Eqs. 3b-3d, 9):

    k(rho)   = kbar + sum_k kappa_k cos(2 pi k rho + phi_k)
    q_s(rho) = dbar + sum_k delta_k cos(2 pi k rho + psi_k)
    eps(rho) =        sum_k upsilon_k cos(2 pi k rho + theta_k)

with ``rho`` the mesh-cycle fraction (``w_m t = 2 pi rho``) and the time origin at
``rho = 0``.

CSV layout: one header line of column names (case-insensitive), ``#`` comment lines
anywhere, comma-separated numbers. The columns, each with its unit in the name:

* position, one of: ``cycle`` (mesh-cycle fraction), ``roll_deg`` or ``roll_rad``
  (pinion roll angle; one mesh cycle is 2 pi / Z1 of pinion rotation, so these need
  the pinion tooth count). Samples may cover any number of cycles, in any order.
* static deflection, one of: ``qs_um`` / ``qs_m`` (the loaded deflection q_s), or
  ``lte_um`` / ``lte_m`` (loaded TE; then ``q_s = LTE - UTE``).
* unloaded TE (optional, default 0): ``ute_um`` / ``ute_m``.
* mesh stiffness (optional): ``k_n_per_um`` / ``k_n_per_m``; without it
  ``k = Fbar / q_s`` (Eq. 9), which needs the mean mesh force.

Each curve is fitted by linear least squares on ``1, cos(2 pi k rho), sin(2 pi k rho)``,
k = 1..K; on uniform samples of one cycle this is the discrete Fourier transform.
The mean of the unloaded TE is dropped (the excitation holds its harmonics only).
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np

from .._errors import ParameterError, check_positive
from ..model.params import MeshExcitation

_POSITION = {"cycle": None, "roll_deg": math.pi / 180.0, "roll_rad": 1.0}
_DEFLECTION = {"qs_um": 1e-6, "qs_m": 1.0}
_LOADED_TE = {"lte_um": 1e-6, "lte_m": 1.0}
_UNLOADED_TE = {"ute_um": 1e-6, "ute_m": 1.0}
_STIFFNESS = {"k_n_per_um": 1e6, "k_n_per_m": 1.0}
KNOWN_COLUMNS = (*_POSITION, *_DEFLECTION, *_LOADED_TE, *_UNLOADED_TE, *_STIFFNESS)


def parse_excitation_csv(text: str, source: str = "CSV") -> dict:
    """Columns of an excitation table, by lower-case name (values as given, unconverted).

    Raises :class:`ParameterError` naming the line or column for a missing header,
    an unknown or repeated column, a row of the wrong length, or a non-number.
    """
    rows, header = [], None
    for lineno, raw in enumerate(io.StringIO(text), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        cells = [c.strip() for c in line.split(",")]
        if header is None:
            header = [c.lower() for c in cells]
            unknown = [c for c in header if c not in KNOWN_COLUMNS]
            if unknown:
                raise ParameterError(f"{source} line {lineno}: unknown column {unknown[0]!r}"
                                     f" (known: {', '.join(KNOWN_COLUMNS)})")
            dup = {c for c in header if header.count(c) > 1}
            if dup:
                raise ParameterError(f"{source} line {lineno}: column {sorted(dup)[0]!r} appears twice")
            continue
        if len(cells) != len(header):
            raise ParameterError(f"{source} line {lineno}: {len(cells)} values for {len(header)} columns")
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            bad = next(c for c in cells if not _is_number(c))
            raise ParameterError(f"{source} line {lineno}: {bad!r} is not a number") from None
    if header is None:
        raise ParameterError(f"{source}: no header line (columns such as cycle, qs_um, k_n_per_um)")
    data = np.asarray(rows, float).reshape(-1, len(header))
    return {name: data[:, i] for i, name in enumerate(header)}


def _is_number(text):
    try:
        float(text)
        return True
    except ValueError:
        return False


def _one_of(columns: dict, options: dict, what: str, source: str, required=True):
    have = [c for c in options if c in columns]
    if len(have) > 1:
        raise ParameterError(f"{source}: give one {what} column, not {' and '.join(have)}")
    if not have:
        if required:
            raise ParameterError(f"{source}: missing the {what} column (one of {', '.join(options)})")
        return None, None
    return have[0], columns[have[0]]


def fit_fourier(cycle, values, harmonics: int = 3):
    """Least-squares fit ``values ~ a_0 + sum_k a_k cos(2 pi k cycle + p_k)``.

    Args:
        cycle: mesh-cycle positions rho (any real numbers; only rho mod 1 matters), (N,).
        values: samples, shape (N,).
        harmonics: K >= 0.

    Returns:
        (a_0, a, p): amplitudes a >= 0 and phases p in (-pi, pi], shape (K,).
    """
    rho = np.asarray(cycle, float)
    x = np.asarray(values, float)
    if rho.shape != x.shape or rho.ndim != 1:
        raise ParameterError(f"cycle and values must be 1-D of one length, got {rho.shape} and {x.shape}")
    if harmonics < 0:
        raise ParameterError(f"harmonics = {harmonics}: must be >= 0")
    if not (np.all(np.isfinite(rho)) and np.all(np.isfinite(x))):
        raise ParameterError("the excitation table holds NaN or inf")
    distinct = np.unique(np.round(np.mod(rho, 1.0), 12)).size
    if distinct < 2 * harmonics + 1:
        raise ParameterError(f"{distinct} distinct positions in the mesh cycle cannot fix"
                             f" {harmonics} harmonics: need at least {2 * harmonics + 1}")
    k = np.arange(1, harmonics + 1)
    ang = 2 * np.pi * np.outer(rho, k)
    basis = np.column_stack([np.ones_like(rho), np.cos(ang), np.sin(ang)])
    coef, *_ = np.linalg.lstsq(basis, x, rcond=None)
    a, b = coef[1:harmonics + 1], coef[harmonics + 1:]
    # a cos(th) + b sin(th) = A cos(th + p) with A cos p = a, A sin p = -b
    return float(coef[0]), np.hypot(a, b), np.arctan2(-b, a)


def fit_excitation(cycle, deflection, stiffness=None, unloaded_te=None, *, force_n=None,
                   harmonics: int = 3, name: str = "mesh") -> MeshExcitation:
    """:class:`MeshExcitation` from sampled curves over the mesh cycle (SI units).

    Args:
        cycle: mesh-cycle fractions rho, shape (N,).
        deflection: static mesh deflection q_s (m), shape (N,).
        stiffness: mesh stiffness k (N/m), shape (N,); default ``force_n / q_s`` (Eq. 9).
        unloaded_te: unloaded TE eps (m), shape (N,); default 0.
        force_n: mean mesh force Fbar (N), needed when ``stiffness`` is None.
        harmonics: Fourier terms K.
        name: the mesh's name in error messages.
    """
    qs = np.asarray(deflection, float)
    if np.any(qs <= 0):
        raise ParameterError(f"{name}: the static deflection q_s must be positive everywhere"
                             f" (smallest {qs.min():.6g} m)")
    if stiffness is None:
        if force_n is None:
            raise ParameterError(f"{name}: no stiffness column; give the mean mesh force to use"
                                 " k = Fbar / q_s (Eq. 9)")
        check_positive("force_n", force_n, "N")
        stiffness = float(force_n) / qs
    k = np.asarray(stiffness, float)
    eps = np.zeros_like(qs) if unloaded_te is None else np.asarray(unloaded_te, float)
    kbar, kappa, phi = fit_fourier(cycle, k, harmonics)
    dbar, delta, psi = fit_fourier(cycle, qs, harmonics)
    _, ups, theta = fit_fourier(cycle, eps, harmonics)
    return MeshExcitation(kbar=kbar, kappa=kappa, phi=phi, dbar=dbar, delta=delta, psi=psi,
                          upsilon=ups, theta=theta, load=None if force_n is None else float(force_n),
                          name=name)


def excitation_from_columns(columns: dict, *, teeth: int | None = None, force_n=None,
                            harmonics: int = 3, name: str = "mesh",
                            source: str = "CSV") -> MeshExcitation:
    """:class:`MeshExcitation` from parsed columns (see :func:`parse_excitation_csv`)."""
    pos_name, pos = _one_of(columns, _POSITION, "position", source)
    if pos.size == 0:
        raise ParameterError(f"{source}: the table has no rows")
    if pos_name == "cycle":
        cycle = pos
    else:
        if teeth is None:
            raise ParameterError(f"{source}: column {pos_name!r} is a roll angle; give the pinion"
                                 " tooth count (teeth) to convert it to mesh cycles")
        check_positive("teeth", teeth)
        cycle = pos * _POSITION[pos_name] * teeth / (2 * np.pi)
    d_name, d = _one_of(columns, _DEFLECTION, "static deflection", source, required=False)
    l_name, lte = _one_of(columns, _LOADED_TE, "loaded TE", source, required=False)
    u_name, ute = _one_of(columns, _UNLOADED_TE, "unloaded TE", source, required=False)
    k_name, k = _one_of(columns, _STIFFNESS, "stiffness", source, required=False)
    if d_name and l_name:
        raise ParameterError(f"{source}: give {d_name!r} or {l_name!r}, not both")
    eps = None if u_name is None else ute * _UNLOADED_TE[u_name]
    if d_name:
        qs = d * _DEFLECTION[d_name]
    elif l_name:
        qs = lte * _LOADED_TE[l_name] - (0.0 if eps is None else eps)
    else:
        raise ParameterError(f"{source}: missing the deflection column (one of"
                             f" {', '.join((*_DEFLECTION, *_LOADED_TE))})")
    stiff = None if k_name is None else k * _STIFFNESS[k_name]
    return fit_excitation(cycle, qs, stiff, eps, force_n=force_n, harmonics=harmonics, name=name)


def read_excitation_csv(path, *, teeth: int | None = None, force_n=None, harmonics: int = 3,
                        name: str = "mesh") -> MeshExcitation:
    """Read a TE / mesh stiffness table (CSV, layout in the module docstring) and fit it.

    Args:
        path: the CSV file.
        teeth: pinion tooth count Z1, needed for roll-angle positions.
        force_n: mean mesh force Fbar (N), needed when there is no stiffness column.
        harmonics: Fourier terms K.
        name: the mesh's name ("mesh1", "mesh2").

    Returns:
        :class:`jaxgear.MeshExcitation` in SI units.
    """
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as err:
        raise ParameterError(f"excitation file {str(p)!r}: {err.strerror}") from None
    cols = parse_excitation_csv(text, source=str(p))
    return excitation_from_columns(cols, teeth=teeth, force_n=force_n, harmonics=harmonics,
                                   name=name, source=str(p))


__all__ = ["parse_excitation_csv", "fit_fourier", "fit_excitation", "excitation_from_columns",
           "read_excitation_csv", "KNOWN_COLUMNS"]
