"""Figures in the paper's style: each function takes finished results and returns a matplotlib
Figure; nothing here runs an analysis or writes a file.

The plotting layer (all of jaxgear's matplotlib), one kind of figure per module:

* :mod:`~jaxgear.plotting.labels`: what the figures call things (panel letters, mesh names,
  the mesh-frequency marks, the backlash law in a title);
* :mod:`~jaxgear.plotting.layout`: where legends and labels go so that they cover no data
  (:func:`legend_outside`, :func:`mesh_grid`, :class:`ClearLabel`);
* :mod:`~jaxgear.plotting.time_history`: one simulated run (:func:`time_history_figure`);
* :mod:`~jaxgear.plotting.sweep`: speed sweeps (:func:`sweep_figure`,
  :func:`waterfall_figure`, :func:`updown_style`, :func:`resonance_marks`);
* :mod:`~jaxgear.plotting.campbell`: the Campbell diagram (:func:`campbell_figure`);
* :mod:`~jaxgear.plotting.modes`: mode shapes (:func:`mode_shapes_figure`);
* :mod:`~jaxgear.plotting.sensitivity`: elasticities (:func:`sensitivity_figure`);
* :mod:`~jaxgear.plotting.orbits`: periodic-orbit branches, multipliers, fold curves;
* :mod:`~jaxgear.plotting.transient`: drive-regen transients (the paper's Figs. 13-15).

Every name that ``jaxgear.plotting`` held as one module is importable from here as before
(the orbit and transient figures from their modules, or from ``jaxgear._plot_orbits`` and
``jaxgear._plot_transient``). Importing the package selects matplotlib's non-interactive
Agg backend, as it always has.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

from ..analysis.spectrum_lines import spectrum_limit_hz  # noqa: E402,F401  (importable from here, as it was)
from ..output import spectrum  # noqa: E402,F401  (importable from here, as it was)
from .campbell import _HARMONIC_STYLES, campbell_figure, campbell_top_hz  # noqa: E402,F401
from .coupled import (bearing_force_figure, bearing_spectrum_figure, bearing_sweep_figure, coupled_campbell_figure,  # noqa: E402,F401
                      coupled_mode_shapes_figure, transient_bearing_figure)
from .labels import (backlash_text, mesh_marks, mesh_names_of, mesh_text, panel_letter,  # noqa: E402,F401
                     paper_notation, sweep_title)
from .layout import (ClearLabel, _obstacles, _segments_hit, clear_label, legend_outside,  # noqa: E402,F401
                     mesh_grid, spread_positions)
from .layout import spread_positions as _spread  # noqa: E402,F401  (its old name)
from .modes import SHAPE_ROUNDOFF, mode_shapes_figure, shape_values  # noqa: E402,F401
from .sensitivity import ELASTICITY_COLORS, sensitivity_figure  # noqa: E402,F401
from .sweep import (resonance_marks, resonance_speeds, sweep_figure, updown_style,  # noqa: E402,F401
                    waterfall_figure)
from .time_history import _backlash_lines, _dominant_hz, _envelope, time_history_figure  # noqa: E402,F401
