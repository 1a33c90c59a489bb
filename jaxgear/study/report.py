"""The report of a design study: statistics and figures of a study's Dataset, in one place.

A design study (:mod:`jaxgear.study`) sweeps many sampled designs of one drivetrain up
and down over one speed grid and stores the results as an :class:`xarray.Dataset`
(:mod:`jaxgear.study.dataset` describes it). This module gathers the functions that turn
such a Dataset into numbers and figures, each defined in the module of its concept:

* :mod:`~jaxgear.study.dataset`: :func:`complete_designs`, :func:`study_band`,
  :func:`sampling`, :func:`parameter_specs` (reading the Dataset);
* :mod:`~jaxgear.study.summaries`: :func:`summaries` (band maximum, largest force
  ratio, jumps and hysteresis inside the speed band, per design), :func:`percentile_bands`;
* :mod:`~jaxgear.study.probability`: :func:`exceedance_probability`,
  :func:`jump_probability` (binomial estimates with their standard errors);
* :mod:`~jaxgear.study.sensitivities`: :func:`sobol_indices` (SALib, on the Saltelli
  sample of a ``"sobol"`` study), :func:`dgsm` (derivative-based bounds on the total
  indices, from ``gradient``), :func:`rank_correlations`, :func:`influential`;
* :mod:`~jaxgear.study.numbers`: :func:`report` (JSON-serialisable numbers);
  :mod:`~jaxgear.study.report_figures`: :func:`figures` (matplotlib Figures, drawn by
  :mod:`~jaxgear.plotting.study`);
* :mod:`~jaxgear.study.report_files`: :func:`write_report`, the only function here that
  touches files: it writes the report, the figures and ``summary.csv`` all at once
  (:func:`jaxgear.output.write_all`).

Rows whose batch did not finish (``complete`` False) hold NaN and are left out of
every statistic.
"""

from .analysed import AnalysedStudy
from .dataset import (branch_names, complete_designs, coordinate_index, coordinate_label, coordinate_scale, in_band,
                      param_names, parameter_specs, sampling, study_band)
from .numbers import MOTION_CODES, report, report_of
from .probability import exceedance_probability, jump_probability
from .report_figures import MAX_LINES, figures, figures_of
from .report_files import REPORT_FILES, summary_columns, write_report
from .sensitivities import dgsm, influential, rank_correlations, sobol_indices, sobol_possible
from .summaries import PERCENTILES, percentile_bands, summaries

__all__ = ["AnalysedStudy", "MAX_LINES", "MOTION_CODES", "PERCENTILES", "REPORT_FILES", "branch_names",
           "complete_designs", "coordinate_index", "coordinate_label", "coordinate_scale", "dgsm",
           "exceedance_probability", "figures", "figures_of", "in_band", "influential", "jump_probability",
           "param_names", "parameter_specs", "percentile_bands", "rank_correlations", "report", "report_of",
           "sampling", "sobol_indices", "sobol_possible", "study_band", "summaries", "summary_columns",
           "write_report"]
