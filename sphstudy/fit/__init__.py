"""Fits of one or two run-spec fields to a reference run or a measured time series: the
fit spec, its checks, the search over a study case store, ``fit.nc`` and the report."""

from .dataset import open_fit
from .load import Fit, load_fit, parse_fit
from .session import FitOutcome, run_fit
from .spec import FitSpec

__all__ = ["Fit", "FitOutcome", "FitSpec", "load_fit", "open_fit", "parse_fit", "run_fit"]
