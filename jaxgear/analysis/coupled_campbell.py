"""The Campbell diagram of a coupled train: natural frequencies over the motor speed with
the gyroscopic split, against the excitation orders (docs/coupled.md, section 5).

At each speed of a grid the modes of :func:`jaxgear.analysis.coupled_modes.coupled_modes`
(each shaft spinning at its own ratio) are taken in ascending order; the k-th frequency
over speed is branch k (no mode tracking: where two branches veer or cross, their
labels follow the rank). The orders per motor revolution are every mesh's tooth order
``Z_driver |ratio of the driver's shaft|`` and its harmonics, the motor ripple order Ze,
and each shaft's once-per-revolution ``|ratio|`` (unbalance and misalignment). A crossing
is where ``order rpm / 60`` meets a branch, located by linear interpolation on the grid.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .._errors import ParameterError, check_speed
from ..model.coupled.train import CoupledTrain
from .coupled_modes import coupled_modes


@dataclasses.dataclass(frozen=True)
class CoupledOrder:
    """An excitation line: ``label``, ``order`` per motor revolution, ``source``."""
    label: str
    order: float
    source: str


@dataclasses.dataclass(frozen=True)
class CoupledCrossing:
    """Where an order line meets a branch: motor speed (rpm), the order, the branch (rank,
    1 = lowest), its frequency (Hz), kind and whirl there."""
    rpm: float
    label: str
    order: float
    branch: int
    frequency_hz: float
    kind: str
    whirl: str


@dataclasses.dataclass(frozen=True)
class CoupledCampbell:
    """The diagram: ``rpm`` (n,), ``frequencies_hz`` (n, branches), ``whirl`` and ``kinds``
    (n, branches) of str, the ``orders`` and the ``crossings``."""
    rpm: np.ndarray
    frequencies_hz: np.ndarray
    kinds: tuple
    whirl: tuple
    orders: tuple
    crossings: tuple
    name: str = ""

    def to_dict(self) -> dict:
        return {"model": "coupled", "rpm": self.rpm.tolist(),
                "frequencies_hz": self.frequencies_hz.T.tolist(),
                "kinds": [list(k) for k in np.asarray(self.kinds).T],
                "whirl": [list(w) for w in np.asarray(self.whirl).T],
                "orders": [dataclasses.asdict(o) for o in self.orders],
                "crossings": [dataclasses.asdict(c) for c in self.crossings]}


def coupled_orders(train: CoupledTrain, harmonics: int = 3) -> tuple:
    """The excitation orders per motor revolution (module docstring)."""
    out = []
    for m in train.meshes:
        g1 = train.body(m.gears[0])
        base = g1.teeth * abs(train.speed_ratio(g1.rotor))
        for h in range(1, harmonics + 1):
            out.append(CoupledOrder(f"mesh {m.name} x{h}" if h > 1 else f"mesh {m.name}", h * base, "mesh"))
    ze = float(np.asarray(train.motor.ze))
    out.append(CoupledOrder("ripple", ze, "ripple"))
    for r in train.rotors:
        out.append(CoupledOrder(f"1x {r.name}", abs(train.speed_ratio(r.name)), "shaft"))
    return tuple(out)


def coupled_campbell(train: CoupledTrain, rpm_min: float, rpm_max: float, points: int = 41,
                     harmonics: int = 3, max_hz: float | None = None) -> CoupledCampbell:
    """The Campbell diagram of ``train`` from ``rpm_min`` to ``rpm_max`` (motor shaft, rpm).

    Args:
        points: speeds of the grid (>= 2).
        harmonics: mesh harmonics per mesh.
        max_hz: highest frequency kept (Hz); default 1.25 x the highest order line's end.
    """
    check_speed("rpm_min", rpm_min)
    check_speed("rpm_max", rpm_max)
    if not rpm_max > rpm_min:
        raise ParameterError(f"--rpm {rpm_min:g}:{rpm_max:g}: need min < max")
    if points < 2:
        raise ParameterError(f"points = {points}: need 2 or more speeds")
    orders = coupled_orders(train, harmonics)
    top = 1.25 * max(o.order for o in orders) * rpm_max / 60.0 if max_hz is None else max_hz
    rpm = np.linspace(rpm_min, rpm_max, points)
    rows, kinds, whirl = [], [], []
    mats = tuple(np.asarray(a) for a in train.matrices())
    for s in rpm:
        md = coupled_modes(train, float(s), matrices=mats)
        rows.append(np.asarray(md.frequencies_hz))
        kinds.append(md.kinds)
        whirl.append(md.whirl)
    n = min(int(np.sum(rows[0] <= top)) + 2, min(r.size for r in rows))
    f = np.stack([r[:n] for r in rows])
    kinds = tuple(tuple(k[:n]) for k in kinds)
    whirl = tuple(tuple(w[:n]) for w in whirl)
    crossings = []
    for o in orders:
        line = o.order * rpm / 60.0
        for b in range(n):
            g = line - f[:, b]
            for i in np.nonzero(np.sign(g[:-1]) * np.sign(g[1:]) < 0)[0]:
                t = g[i] / (g[i] - g[i + 1])
                r = rpm[i] + t * (rpm[i + 1] - rpm[i])
                j = i if t < 0.5 else i + 1
                crossings.append(CoupledCrossing(float(r), o.label, o.order, b + 1,
                                                 float(o.order * r / 60.0), kinds[j][b], whirl[j][b]))
    crossings.sort(key=lambda c: (c.rpm, c.order))
    return CoupledCampbell(rpm, f, kinds, whirl, orders, tuple(crossings), train.name)


def nearest_crossing(train: CoupledTrain, rpm: float, harmonics: int = 3, matrices=None) -> dict:
    """The excitation order and the coupled mode whose crossing lies nearest to motor speed
    ``rpm``: over every order o (:func:`coupled_orders`) and every mode f_k at that speed,
    the pair with the smallest ``|o rpm / 60 - f_k| / f_k``. A response peak at ``rpm`` sits
    at such a crossing; the pair names it.

    Returns {order, source, label, frequency_hz (o rpm / 60), mode (1 = lowest), mode_hz,
    kind, whirl, mismatch (relative)}."""
    md = coupled_modes(train, float(rpm), matrices=matrices)
    f = np.asarray(md.frequencies_hz)
    best = None
    for o in coupled_orders(train, harmonics):
        fe = o.order * rpm / 60.0
        k = int(np.argmin(np.abs(f - fe)))
        mis = abs(fe - f[k]) / f[k]
        if best is None or mis < best["mismatch"]:
            best = {"order": o.order, "source": o.source, "label": o.label, "frequency_hz": float(fe),
                    "mode": k + 1, "mode_hz": float(f[k]), "kind": md.kinds[k], "whirl": md.whirl[k],
                    "mismatch": float(mis)}
    return best
