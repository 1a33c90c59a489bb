"""Former home of the fold analyses, kept so that old imports work: now
:mod:`jaxgear.analysis.periodic.folds`."""

from .periodic.folds import (FoldCurve, _cusp, _follow, _left_null, _residual_rates,  # noqa: F401
                             fold_curve, fold_gradient, locate_fold)

__all__ = ["fold_gradient", "locate_fold", "FoldCurve", "fold_curve"]
