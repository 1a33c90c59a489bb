"""The periodic-orbit figures, now :mod:`jaxgear.plotting.orbits`; this module keeps the old
import path (``from jaxgear._plot_orbits import branch_figure``) working."""

from .plotting.labels import mesh_text, panel_letter  # noqa: F401  (importable from here, as they were)
from .plotting.layout import clear_label, legend_outside  # noqa: F401
from .plotting.orbits import (KIND_LABELS, KIND_LEGEND, KIND_MARKERS, _as_list, branch_figure,  # noqa: F401
                              coexistence_band, compress_radius, fold_curve_figure, multipliers_figure,
                              parameter_axis, stability_runs)
from .plotting.orbits import __all__  # noqa: F401
