"""Residual plots four in one: normal probability, versus fits, histogram, versus order."""

from __future__ import annotations

import numpy as np
import seaborn as sns
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from ...analysis.model import FittedModel
from ._common import BLUE, RED, new_figure, normal_scores, percent_axis, themed


def residual_bins(n_runs: int) -> int:
    """Bins of the residual histogram: about sqrt(n) + 1, at least 5 and at most 20."""
    return max(5, min(20, int(np.sqrt(n_runs)) + 1))


@themed
def residual_plots(fit: FittedModel) -> Figure:
    """Minitab's four-in-one residual plots of a fitted model.

    Returns
    -------
    Figure
        Four axes: normal probability plot, residuals versus fitted values,
        histogram (``seaborn.histplot``, :func:`residual_bins` equal bins over the residuals' range),
        residuals versus observation order.
    """
    residuals = np.asarray(fit.results.resid, dtype=float)
    fitted = np.asarray(fit.results.fittedvalues, dtype=float)
    figure = new_figure(8.0, 6.0)
    (normal, versus_fits), (histogram, versus_order) = figure.subplots(2, 2)
    scores = normal_scores(residuals)
    sns.scatterplot(x=residuals, y=scores, ax=normal, s=18, color=BLUE, edgecolor="white", linewidth=0.4)
    spread = residuals.std(ddof=1) if len(residuals) > 1 else 0.0
    line = np.linspace(scores.min(), scores.max(), 20)
    normal.plot(residuals.mean() + spread * line, line, color=RED, linewidth=1.0)
    percent_axis(normal)
    normal.set_xlabel("Residual")
    normal.set_title("Normal Probability Plot", fontsize=9)
    sns.scatterplot(x=fitted, y=residuals, ax=versus_fits, s=18, color=BLUE, edgecolor="white", linewidth=0.4)
    versus_fits.axhline(0.0, color="0.5", linewidth=0.8)
    versus_fits.set_xlabel("Fitted Value")
    versus_fits.set_ylabel("Residual")
    versus_fits.set_title("Versus Fits", fontsize=9)
    sns.histplot(x=residuals, bins=residual_bins(len(residuals)), ax=histogram, color=BLUE, alpha=0.85)
    histogram.set_xlabel("Residual")
    histogram.set_ylabel("Frequency")
    histogram.yaxis.set_major_locator(MaxNLocator(integer=True, steps=[1, 2, 5, 10]))  # counts: no 2.5 runs
    histogram.set_title("Histogram", fontsize=9)
    order = np.arange(1, len(residuals) + 1)
    versus_order.plot(order, residuals, marker="o", markersize=3, color=BLUE, linewidth=0.8)
    versus_order.axhline(0.0, color="0.5", linewidth=0.8)
    versus_order.set_xlabel("Observation Order")
    versus_order.set_ylabel("Residual")
    versus_order.set_title("Versus Order", fontsize=9)
    figure.suptitle(f"Residual Plots for {fit.response}", fontsize=10)
    figure.tight_layout()
    return figure
