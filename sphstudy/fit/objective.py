"""The misfit of a model series against a reference, and the uncertainty of an optimum
from the misfit's curvature (docs/choices.md, "Fits").

The model is interpolated linearly onto the reference's sample times inside the
window; residuals are divided by the RMS of the reference there (``relative``) or kept
in the variable's units (``absolute``). Whatever the norm, the mean squared residual is
kept too: the uncertainty is the least-squares one, the parameter change that raises
the sum of squared residuals by the residual variance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .selection import Series

__all__ = ["UNCERTAINTY_NOTE", "Comparison", "Misfit", "uncertainty"]

UNCERTAINTY_NOTE = (
    "least-squares uncertainty from the curvature of the mean squared residual J2 around the "
    "optimum: the parameter change that raises the sum of squared residuals by the residual "
    "variance, covariance 2 J2* / n times the inverse Hessian of J2 (one parameter: "
    "sqrt(2 J2* / (n J2''))), the Hessian from a quadratic fitted to the evaluations within "
    "one grid step of the optimum; it assumes independent residuals, so correlated "
    "residuals (model error, smooth noise) make it a lower bound"
)


@dataclass(frozen=True)
class Misfit:
    """The objective of one evaluation, its mean squared residual and the samples compared."""

    value: float
    mean_square: float
    samples: int


class Comparison:
    """One reference series inside the window, ready to be compared with model series."""

    def __init__(self, reference: Series, window: tuple[float, float] | None, norm: str,
                 scale: str):
        t0, t1 = window if window is not None else (reference.t[0], reference.t[-1])
        inside = (reference.t >= t0) & (reference.t <= t1)
        self.t, self.y = reference.t[inside], reference.y[inside]
        self.norm = norm
        rms = float(np.sqrt(np.mean(self.y ** 2))) if len(self.y) else 0.0
        if scale == "relative" and not rms > 0:
            raise ValueError("the reference is zero over the window: use scale: absolute")
        self.scale = rms if scale == "relative" else 1.0

    def covers(self, model: Series) -> bool:
        """Whether `model` has samples over every compared time."""
        span = max(abs(self.t[-1]), 1e-300) * 1e-9
        return bool(len(model.t)) and model.t[0] <= self.t[0] + span and model.t[-1] >= self.t[-1] - span

    def residuals(self, model: Series) -> np.ndarray:
        """Scaled model minus reference at the compared times (`model` covering them)."""
        return (np.interp(self.t, model.t, model.y) - self.y) / self.scale

    def misfit(self, model: Series) -> Misfit | None:
        """The misfit of `model`; None when it does not cover the compared times."""
        if not self.covers(model):
            return None
        r = self.residuals(model)
        value = {"l2": lambda: np.sqrt(np.mean(r ** 2)), "l1": lambda: np.mean(np.abs(r)),
                 "linf": lambda: np.max(np.abs(r))}[self.norm]()
        return Misfit(float(value), float(np.mean(r ** 2)), len(r))


def _design(d: np.ndarray) -> np.ndarray:
    """Columns of a quadratic in the offsets `d` (points x parameters)."""
    columns = [np.ones(len(d)), *d.T]
    for a in range(d.shape[1]):
        for b in range(a, d.shape[1]):
            columns.append(d[:, a] * d[:, b])
    return np.column_stack(columns)


def uncertainty(u: np.ndarray, mean_square: np.ndarray, best: int, steps: np.ndarray,
                samples: int) -> np.ndarray:
    """Standard uncertainty, in `u` (fractions of the bounds), of each parameter at the
    optimum `u[best]`, from the evaluations `u` (points x parameters) with mean squared
    residuals `mean_square`; the fit of the quadratic uses those within `steps` (one
    grid step per parameter) of the optimum. NaN where the curvature is not positive
    or the points do not determine it."""
    nparam = u.shape[1]
    d = u - u[best]
    near = np.all(np.abs(d) <= steps * (1 + 1e-9), axis=1) & np.isfinite(mean_square)
    design = _design(d[near])
    nan = np.full(nparam, np.nan)
    if len(design) < design.shape[1] or np.linalg.matrix_rank(design) < design.shape[1]:
        return nan
    coef = np.linalg.lstsq(design, mean_square[near], rcond=None)[0]
    hessian = np.zeros((nparam, nparam))
    k = 1 + nparam
    for a in range(nparam):
        for b in range(a, nparam):
            hessian[a, b] = hessian[b, a] = coef[k] * (2.0 if a == b else 1.0)
            k += 1
    if np.any(np.linalg.eigvalsh(hessian) <= 0):
        return nan
    covariance = 2.0 * mean_square[best] / samples * np.linalg.inv(hessian)
    return np.sqrt(np.diag(covariance))
