"""The drive-regen transient figures, now :mod:`jaxgear.plotting.transient`; this module keeps
the old import path (``from jaxgear._plot_transient import force_figure``) working."""

from .analysis.transient import spectrogram  # noqa: F401  (importable from here, as it was)
from .plotting.layout import legend_outside as _legend  # noqa: F401  (its old private wrapper)
from .plotting.transient import (_arrays, _mark_reversals, _mesh_panel, _names,  # noqa: F401
                                 displacement_figure, force_figure, spectrogram_figure)
