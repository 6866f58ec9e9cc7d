"""The README's weld-calibration figure from a finished ``sphstudy fit
studies/weld_calibration.yaml -o DIR``: the best disconnect factor against the weld's
spall strength over the bulk iron's, and each fit's misfit beside those of the welded
(f = 0) and disconnected (f = 1) models, the difference a factor must resolve.

    python studies/plot_weld_calibration.py DIR docs/img/weld_calibration.png
"""

import sys

import numpy as np
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

BULK_PMIN = -10.0e9  # the seed scene's iron (studies/seed_failure.yaml)


def main(directory: str, out: str) -> None:
    ds = xr.open_dataset(f"{directory}/fit.nc")
    ratio = ds.pmin.values / BULK_PMIN
    factor = ds.optimum.isel(parameter=0).values
    error = ds.uncertainty.isel(parameter=0).values
    values = ds.value.isel(parameter=0).values

    def misfit_at(f):
        return ds.objective.isel(evaluation=int(np.flatnonzero(values == f)[0])).values

    fig = Figure(figsize=(6.4, 6.4))
    FigureCanvasAgg(fig)
    top, middle, bottom = fig.subplots(3, 1, sharex=True)
    top.errorbar(ratio, factor, yerr=error, marker="o", capsize=3)
    top.set_ylabel("best disconnect factor")
    middle.plot(ratio, ds.objective_at_optimum.values, "o-", label="best factor")
    middle.plot(ratio, misfit_at(0.0), "s--", label="welded (f = 0)")
    middle.plot(ratio, misfit_at(1.0), "^--", label="disconnected (f = 1)")
    middle.set_yscale("symlog", linthresh=1e-3)  # a misfit of 0 (the same run) shows
    middle.set_ylabel("misfit of the COM\nseparation (rel. RMS)")
    middle.legend(fontsize=7)
    bottom.plot(ratio, ds.reference_final_interface_gap.values, "o-", label="weld run")
    bottom.plot(ratio, ds.best_final_interface_gap.values, "s--", label="best factor")
    bottom.set_ylabel("final interface gap (cm)")
    bottom.set_xlabel("weld spall strength / bulk iron's (|pmin| / 10 GPa)")
    bottom.set_xscale("log")
    bottom.legend(fontsize=7)
    fig.suptitle("partial-disconnect factor fitted to explicit welds (seed scene)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=120)


if __name__ == "__main__":
    main(*sys.argv[1:3])
