"""A design study's Dataset with the statistics its report and its figures share, computed once."""

from __future__ import annotations

import math

from .._errors import ParameterError
from .dataset import complete_designs, coordinate_index, coordinate_scale, param_names, parameter_specs
from .sensitivities import dgsm, influential, rank_correlations, sobol_indices, sobol_possible
from .summaries import summaries


class AnalysedStudy:
    """Everything the report and the figures share, computed once.

    Built from a study Dataset ``ds`` and the report's options (``threshold`` in m, ``band``,
    ``coordinate``, ``jump_rtol``: see :func:`jaxgear.study.report.report`): the complete rows
    ``dc``, the summaries ``summ``, the coordinate drawn and its display ``scale`` and ``unit``,
    the Sobol indices (or why skipped), the DGSM bounds, the rank correlations and the most
    influential parameters ``top``.
    """

    def __init__(self, ds, *, threshold=None, band=None, coordinate=0, jump_rtol=0.25):
        if threshold is not None:
            t = float(threshold)
            if not (math.isfinite(t) and t >= 0):
                raise ParameterError(f"threshold = {threshold!r} m: must be finite and >= 0")
        self.ds = ds
        self.dc = complete_designs(ds)
        self.threshold = None if threshold is None else float(threshold)
        self.summ = summaries(ds, band=band, coordinate=coordinate, jump_rtol=jump_rtol)
        self.coordinate = coordinate_index(self.dc, coordinate)
        self.scale, self.unit = coordinate_scale(self.dc, self.coordinate)
        self.names = param_names(self.dc)
        self.specs = parameter_specs(ds)
        y = self.summ["band_max"].values
        self.sobol_skipped = sobol_possible(ds)
        self.sobol = None
        if self.sobol_skipped is None:
            try:
                self.sobol = sobol_indices(ds, y)
            except ParameterError as err:
                self.sobol_skipped = str(err)
        self.dgsm = dgsm(ds) if "gradient" in ds and "objective" in ds else None
        self.rank = rank_correlations(ds, y)
        self.top = influential(ds, y, k=min(3, max(1, len(self.names))), _sobol=self.sobol) if self.names else None
