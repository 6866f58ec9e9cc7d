"""Fits of one or two run-spec fields to a reference run or a measured time series: the
fit spec, its checks, the search over a study case store, ``fit.nc`` and the report."""

from ..lazy import exports

__all__ = ["Fit", "FitOutcome", "FitSpec", "load_fit", "open_fit", "parse_fit", "run_fit"]
__getattr__, __dir__ = exports(__name__, {
    "open_fit": ".dataset", "Fit": ".load", "load_fit": ".load", "parse_fit": ".load",
    "FitOutcome": ".session", "run_fit": ".session", "FitSpec": ".spec"})
