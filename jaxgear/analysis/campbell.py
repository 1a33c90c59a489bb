"""Campbell diagram of any gear train: natural frequencies against the excitation orders.

The linearised model (every mesh in drive-side contact, mean stiffness,
:func:`jaxgear.modes`) has natural frequencies that do not depend on speed. Each
excitation is a line ``f = order * rpm / 60`` in the (speed, frequency) plane, with
the order counted per motor revolution:

* mesh j and its harmonics: ``k * mesh_orders[j]``, k = 1..``harmonics``
  (labels ``"m1 x1"``, ``"m1 x2"``, ... by mesh name). Meshes whose orders agree to
  :data:`ORDER_RTOL` (the meshes of a planetary stage all share one) are one line,
  labelled with their names joined (:func:`join_names`: ``"stage.sp1-3 & stage.rp1-3 x1"``);
* the motor ripple: ``k * Ze`` for every ripple harmonic of the motor, at least the
  first (labels ``"ripple x1"``, ...), whatever the ripple amplitude.

A line meets mode n at ``rpm = 60 f_n / order`` (:func:`crossing_speeds`); the crossings
inside the speed range (:func:`crossings_in_range`) are where the linear theory puts the
resonances. This is the package's one resonance-speed computation: :func:`resonance_speeds`
(``jaxgear.resonance_speeds``, of a system's modes) and the resonances marked on the sweep
figures use it. Numbers only, no I/O: the figure is :func:`jaxgear.plotting.campbell_figure`,
the command ``jaxgear campbell``.
"""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np

from ..model.coupled.train import torsional_only
from .._errors import ParameterError, check_speed
from ..model.graph import as_train
from ..model.mechanics import is_grounded
from .modes import modes


@dataclasses.dataclass(frozen=True)
class Order:
    """One excitation line of the diagram.

    Attributes:
        label: ``"<source> x<k>"``: ``"m1 x1"``, ``"stage.sp1-3 & stage.rp1-3 x1"``,
            ``"ripple x1"``.
        order: excitation frequency per motor revolution (f = order * rpm / 60).
        source: the mesh name, the names of the meshes that share this order joined
            (:func:`join_names`), or ``"ripple"``.
        harmonic: k.
        meshes: the names of the meshes of this line, in the train's order (empty for
            the ripple).
    """

    label: str
    order: float
    source: str
    harmonic: int
    meshes: tuple = ()


@dataclasses.dataclass(frozen=True)
class Crossing:
    """An order line meeting a natural frequency inside the speed range.

    Attributes:
        rpm: motor speed of the crossing, ``60 f_n / order`` (rev/min).
        label: the order's label (``"m1 x1"``, ``"ripple x1"``).
        order: the order (per motor revolution).
        mode: mode number, 1 = the lowest natural frequency.
        frequency_hz: the natural frequency f_n (Hz).
    """

    rpm: float
    label: str
    order: float
    mode: int
    frequency_hz: float

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class CampbellResult:
    """Natural frequencies, excitation orders and their crossings over a speed range.

    Attributes:
        rpm_range: (rpm_min, rpm_max), motor speed (rev/min).
        model: ``"drive"`` (drive-mode model, balanced load) or ``"general"``.
        frequencies_hz: undamped natural frequencies (Hz), ascending, shape (n,);
            the same at every speed.
        damping_ratios: modal damping ratios, shape (n,).
        orders: the excitation lines, a tuple of :class:`Order`.
        crossings: the crossings inside ``rpm_range``, a tuple of :class:`Crossing`
            sorted by speed.
    """

    rpm_range: tuple
    model: str
    frequencies_hz: np.ndarray
    damping_ratios: np.ndarray
    orders: tuple
    crossings: tuple

    @property
    def order_values(self) -> np.ndarray:
        """The orders per motor revolution, shape (O,)."""
        return np.array([o.order for o in self.orders], float)

    @property
    def order_labels(self) -> tuple:
        return tuple(o.label for o in self.orders)

    def lines(self, rpm) -> np.ndarray:
        """Excitation frequencies (Hz) ``order * rpm / 60``, shape (O, len(rpm))."""
        return self.order_values[:, None] * np.atleast_1d(np.asarray(rpm, float))[None, :] / 60.0

    def crossing_speeds(self) -> np.ndarray:
        """``60 f_n / order`` (rev/min) for every (order, mode), in range or not; shape (O, n)
        (:func:`crossing_speeds`)."""
        return crossing_speeds(self.frequencies_hz, self.order_values)

    def to_dict(self) -> dict:
        """Plain-Python form for JSON: range, model, frequencies, orders, crossings."""
        return {
            "rpm_range": [float(self.rpm_range[0]), float(self.rpm_range[1])],
            "model": self.model,
            "frequencies_hz": self.frequencies_hz.tolist(),
            "damping_ratios": self.damping_ratios.tolist(),
            "orders": [dataclasses.asdict(o) for o in self.orders],
            "crossings": [c.to_dict() for c in self.crossings],
        }


def _check_range(rpm_min, rpm_max):
    try:
        lo, hi = float(rpm_min), float(rpm_max)
    except (TypeError, ValueError):
        raise ParameterError(f"rpm range = ({rpm_min!r}, {rpm_max!r}): need two numbers (rev/min)") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or not (0.0 < lo < hi):
        raise ParameterError(f"rpm range = {lo:g}:{hi:g} rev/min: need 0 < rpm_min < rpm_max, finite")
    check_speed("rpm_max", hi)
    return lo, hi


#: Mesh orders within this relative difference are one excitation line (one label, one
#: crossing per mode): they excite the same frequency at every speed.
ORDER_RTOL = 1e-6


def join_names(names) -> str:
    """Names joined for one label, runs of numbered names as ranges.

    ``("stage.sp1", "stage.rp1", "stage.sp2", "stage.rp2", "stage.sp3", "stage.rp3")``
    gives ``"stage.sp1-3 & stage.rp1-3"``; names that do not end in a number, or fewer
    than three numbers that run on, are listed as they are (``"m1 & m3"``). Stems keep
    the order in which they first appear. ``" & "``, not a comma, so that the label
    reads as one item in a comma-separated list.
    """
    stems: dict = {}
    for n in names:
        m = re.fullmatch(r"(.*?)(\d+)", n)
        stem, num = (m.group(1), int(m.group(2))) if m else (n, None)
        stems.setdefault(stem, []).append((num, n))
    parts = []
    for stem, items in stems.items():
        nums = [k for k, _ in items]
        if None in nums or len(items) < 3 or nums != list(range(nums[0], nums[0] + len(nums))):
            parts += [n for _, n in items]
        else:
            parts.append(f"{stem}{nums[0]}-{nums[-1]}")
    return " & ".join(parts)


def mesh_groups(names, orders, rtol: float = ORDER_RTOL) -> list:
    """[(order, (name, ...)), ...]: the meshes grouped by equal order (to ``rtol``),
    each group in the train's mesh order, the groups in the order of their first mesh."""
    groups: list = []
    for name, o in zip(names, (float(x) for x in orders)):
        for g in groups:
            if abs(o - g[0]) <= rtol * max(abs(o), abs(g[0])):
                g[1].append(name)
                break
        else:
            groups.append((o, [name]))
    return [(o, tuple(n)) for o, n in groups]


def excitation_orders(system, harmonics: int = 3) -> tuple:
    """The excitation lines of ``system``: mesh orders x 1..harmonics, then ripple k Ze.

    Meshes with the same order (:data:`ORDER_RTOL`) make one line per harmonic.
    """
    if isinstance(harmonics, bool) or not isinstance(harmonics, (int, np.integer)) or harmonics < 1:
        raise ParameterError(f"harmonics = {harmonics!r}: need a whole number >= 1")
    train = as_train(system)
    out = []
    for o, names in mesh_groups(train.mesh_names, train.mesh_orders):
        source = join_names(names)
        for k in range(1, int(harmonics) + 1):
            out.append(Order(f"{source} x{k}", k * o, source, k, names))
    ze = float(np.asarray(train.motor.ze))
    n_ripple = max(1, int(np.size(np.asarray(train.motor.ripple))))
    for k in range(1, n_ripple + 1):
        out.append(Order(f"ripple x{k}", k * ze, "ripple", k))
    return tuple(out)


def crossing_speeds(frequencies_hz, orders) -> np.ndarray:
    """The speeds (rev/min) at which each excitation order meets each natural frequency:
    ``60 f_n / order`` (the line ``f = order rpm / 60`` meets ``f = f_n``; docs/model.md,
    "Excitations"), shape (orders, frequencies), whatever their sign or range.

    Args:
        frequencies_hz: natural frequencies f_n (Hz), shape (n,).
        orders: excitation orders per motor revolution, shape (O,).
    """
    f = np.atleast_1d(np.asarray(frequencies_hz, float))
    o = np.atleast_1d(np.asarray(orders, float))
    return 60.0 * f[None, :] / o[:, None]


def crossings_in_range(frequencies_hz, orders, rpm_range) -> list:
    """The crossings of :func:`crossing_speeds` inside a speed range: a list of
    ``(order index k, mode index i, rpm)`` with ``rpm_min <= rpm <= rpm_max`` (rev/min, ends
    included), by order, then by mode; frequencies that are not finite and positive (no
    mode) have none. The one place where resonance speeds are found: the Campbell diagram's
    crossings (:func:`campbell`) and the resonances marked on sweep figures
    (:func:`jaxgear.plotting.resonance_marks`) are these.
    """
    lo, hi = rpm_range
    f = np.atleast_1d(np.asarray(frequencies_hz, float))
    speeds = crossing_speeds(f, orders)
    mode = np.isfinite(f) & (f > 0)
    return [(k, i, speeds[k, i]) for k in range(speeds.shape[0]) for i in range(f.size)
            if mode[i] and lo <= speeds[k, i] <= hi]


def resonance_speeds(system, orders, dof=None) -> np.ndarray:
    """Speeds (rev/min) where excitation order ``orders[i]`` meets natural frequency f_n:
    ``60 f_n / order`` (linearised modes, :func:`jaxgear.modes`; :func:`crossing_speeds`).
    Shape (orders, modes)."""
    orders = np.atleast_1d(np.asarray(orders, float))
    if not np.all(np.isfinite(orders)) or not np.all(orders > 0):
        raise ParameterError(f"orders = {orders.tolist()!r}: must be finite and positive")
    return crossing_speeds(modes(system, dof).frequencies_hz, orders)


def campbell(system, rpm_min, rpm_max, *, dof=None, harmonics: int = 3) -> CampbellResult:
    """Campbell diagram of ``system`` between ``rpm_min`` and ``rpm_max`` (motor rev/min).

    Args:
        system: a :class:`jaxgear.GearTrain` or the paper's Drivetrain.
        rpm_min, rpm_max: the speed range (rev/min on the motor shaft), 0 < min < max.
        dof: the load model, as in :func:`jaxgear.modes` (2 / "drive", 3 / "general";
            None: the train's default).
        harmonics: mesh harmonics per mesh (k = 1..harmonics).

    Returns:
        :class:`CampbellResult`; a crossing is listed for every (order, mode) whose
        speed ``60 f_n / order`` lies in [rpm_min, rpm_max] (ends included).
    """
    torsional_only(system, "campbell (torsional; coupled_campbell for a coupled train)")
    lo, hi = _check_range(rpm_min, rpm_max)
    train = as_train(system)
    orders = excitation_orders(train, harmonics)
    grounded = is_grounded(train, dof)
    m = modes(train, grounded)
    f = np.asarray(m.frequencies_hz, float)
    zeta = np.asarray(m.damping_ratios, float)
    crossings = [Crossing(float(r), orders[k].label, float(orders[k].order), i + 1, float(f[i]))
                 for k, i, r in crossings_in_range(f, [o.order for o in orders], (lo, hi))]
    crossings.sort(key=lambda c: (c.rpm, c.mode, c.label))
    return CampbellResult(rpm_range=(lo, hi), model="general" if grounded else "drive",
                          frequencies_hz=f, damping_ratios=zeta, orders=orders,
                          crossings=tuple(crossings))


__all__ = ["CampbellResult", "Crossing", "Order", "campbell", "crossing_speeds", "crossings_in_range",
           "excitation_orders", "join_names", "mesh_groups", "resonance_speeds", "ORDER_RTOL"]
