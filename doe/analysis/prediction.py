"""Predictions of a fitted model with their standard errors, confidence and prediction intervals.

For a setting with design-matrix row ``x0`` the fit is ``x0'b``, its standard
error ``SE Fit = s sqrt(x0' (X'X)^-1 x0)``; the confidence interval for the
mean response is ``Fit -+ t(1 - alpha/2; DF error) SE Fit`` and the
prediction interval for a new run ``Fit -+ t s sqrt(1 + x0'(X'X)^-1 x0)``, as
Minitab's Predict prints them (statsmodels ``get_prediction``). When the model
is fitted to a Box-Cox transformed response, Fit and the interval ends are
back-transformed to the response's units (the transformation is monotone, so
the intervals keep their coverage; an end beyond the range of ``y^lambda`` is
0 or unbounded, printed ``*``); SE Fit stays on the transformed scale.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..errors import DoeInputError
from ..limits import SIGNIFICANCE
from .model import FittedModel

INTERVALS = ("both", "confidence", "prediction")


def prediction_table(fit: FittedModel, frame: pd.DataFrame, interval: str = "both",
                     alpha: float = 0.05) -> pd.DataFrame:
    """Fit, SE Fit and the intervals at the settings of ``frame`` (natural units; blocks averaged over).

    Parameters
    ----------
    fit : FittedModel
    frame : DataFrame
        One row per setting, a column per factor.
    interval : {"both", "confidence", "prediction"}
        Which intervals to give.
    alpha : float
        1 - confidence level (0.05: 95 % intervals).

    Returns
    -------
    DataFrame
        ``Fit, SE Fit`` then ``CI Low, CI High`` and/or ``PI Low, PI High``;
        ``attrs["level"]`` is the confidence level in percent. SE and the
        intervals are NaN when the model has no error degrees of freedom.
    """
    if interval not in INTERVALS:
        raise DoeInputError(f"interval {interval!r}: choose one of {', '.join(INTERVALS)}")
    alpha = SIGNIFICANCE.check(alpha, "alpha")
    exog = fit.design_matrix(frame)
    fitted = exog @ np.asarray(fit.results.params, dtype=float)
    if fit.df_error > 0:
        with np.errstate(divide="ignore", invalid="ignore"):
            summary = fit.results.get_prediction(exog).summary_frame(alpha=alpha)
        se = summary["mean_se"].to_numpy(float)
        ci = summary[["mean_ci_lower", "mean_ci_upper"]].to_numpy(float)
        pi = summary[["obs_ci_lower", "obs_ci_upper"]].to_numpy(float)
    else:
        se = np.full(len(fitted), np.nan)
        ci = pi = np.full((len(fitted), 2), np.nan)
    table = pd.DataFrame({"Fit": fit.to_response_scale(fitted), "SE Fit": se}, index=frame.index)
    for kind, ends in (("CI", ci), ("PI", pi)):
        if interval in ("both", "confidence" if kind == "CI" else "prediction"):
            # A negative lambda reverses the order of the ends when they are back-transformed.
            back = np.sort(np.column_stack([_back_end(fit, ends[:, 0]), _back_end(fit, ends[:, 1])]), axis=1)
            table[f"{kind} Low"], table[f"{kind} High"] = back[:, 0], back[:, 1]
    table.attrs["level"] = 100.0 * (1.0 - alpha)
    return table


def _back_end(fit: FittedModel, values: np.ndarray) -> np.ndarray:
    """Interval ends in the response's units: an end at or below 0 on the ``y^lambda`` scale is the edge of the
    response's range, 0 for a positive lambda and unbounded (inf) for a negative one."""
    lam = fit.boxcox_lambda
    if lam is None or lam == 0:
        return fit.to_response_scale(values)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(values > 0, np.abs(values) ** (1.0 / lam), 0.0 if lam > 0 else np.inf)
