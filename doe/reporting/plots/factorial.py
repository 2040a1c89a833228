"""Factorial plots of data means: main effects, and the interaction plot matrix."""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ...analysis.factors import require_columns
from ...analysis.data import numeric_response
from ...errors import DoeInputError
from ._common import BLUE, new_figure, themed

#: Levels above which a numeric factor is drawn on a numeric axis rather than at equally spaced levels.
MAX_LABELLED_LEVELS = 10


@themed
def main_effects_plot(frame: pd.DataFrame, response: str, factors: Sequence[str]) -> Figure:
    """Mean response at each level of each factor, with the grand mean dashed (Minitab's data means).

    Parameters
    ----------
    frame : DataFrame
        One row per run.
    response : str
    factors : sequence of str

    Returns
    -------
    Figure
        One axes per factor, sharing the y axis; one line each.
    """
    data = _plot_data(frame, response, factors)
    ncols = min(len(factors), 4)
    nrows = -(-len(factors) // ncols)
    figure = new_figure(2.6 * ncols + 0.6, 2.6 * nrows + 0.8)
    axes = figure.subplots(nrows, ncols, sharey=True, squeeze=False).ravel()
    grand_mean = data[response].mean()
    for ax, name in zip(axes, factors):
        means = data.groupby(name, sort=True)[response].mean()
        x = _positions(ax, means.index)
        ax.plot(x, means.to_numpy(), marker="o", color=BLUE)
        ax.axhline(grand_mean, color="0.5", linestyle="--", linewidth=0.8)
        ax.set_xlabel(name)
    for ax in axes[len(factors):]:
        ax.set_visible(False)
    for row in range(nrows):
        axes[row * ncols].set_ylabel(f"Mean of {response}")
    figure.suptitle(f"Main Effects Plot for {response} (data means)", fontsize=10)
    figure.tight_layout()
    return figure


@themed
def interaction_plot_matrix(frame: pd.DataFrame, response: str, factors: Sequence[str],
                            max_levels: int = 6, fit=None) -> Figure:
    """Matrix of interaction plots: panel (i, j) has factor j on x and one line per level of factor i.

    A numeric factor with more than three levels (the axial and centre points
    of a central composite design) is traced at three levels only: low,
    centre and high, the three levels with the most runs (with ``fit``, its
    coded -1, 0 and +1), never one legend entry per axial value.

    Parameters
    ----------
    frame : DataFrame
    response : str
    factors : sequence of str
        At least two, each with at most ``max_levels`` distinct values (data means).
    max_levels : int
    fit : FittedModel, optional
        Draw the fitted means instead of the data means: the model's
        prediction with the other factors at their centre (categorical ones at
        their first level), so any design gets an interaction plot.

    Returns
    -------
    Figure
        A k x k grid; the diagonal names the factors.
    """
    if len(factors) < 2:
        raise DoeInputError("an interaction plot needs at least two factors")
    data = _plot_data(frame, response, factors)
    if fit is None:
        for name in factors:
            if data[name].nunique() > max_levels:
                raise DoeInputError(f"interaction plot: factor {name!r} has {data[name].nunique()} distinct values; "
                                    f"it needs at most {max_levels} (a factorial-type design), or pass the fit")
    k = len(factors)
    figure = new_figure(min(2.2 * k + 0.6, 11.0), min(2.0 * k + 0.7, 8.0))
    axes = figure.subplots(k, k, sharey=True, squeeze=False)
    for i, trace in enumerate(factors):
        for j, name in enumerate(factors):
            ax = axes[i, j]
            if i == j:
                ax.text(0.5, 0.5, trace, ha="center", va="center", transform=ax.transAxes, fontsize=10)
                ax.set_xticks([])
                continue
            means = (_fitted_means(fit, data, trace, name) if fit is not None else
                     data[data[trace].isin(_trace_levels(data[trace]))]
                     .groupby([trace, name], sort=True, observed=True)[response].mean().unstack(trace))
            x = _positions(ax, means.index)
            for level in means.columns:
                ax.plot(x, means[level].to_numpy(dtype=float), marker="o", markersize=3, label=f"{_label(level)}")
            if j == (k - 1 if i != k - 1 else k - 2):  # one legend per trace factor, at the row's end
                ax.legend(fontsize=7, loc="best", title=trace, title_fontsize=7)
            ax.set_xlabel(name, fontsize=8)
            ax.tick_params(labelsize=7)
    kind = "fitted means" if fit is not None else "data means"
    figure.suptitle(f"Interaction Plot for {response} ({kind})", fontsize=10)
    figure.tight_layout()
    return figure


def _trace_levels(values: pd.Series) -> list:
    """Levels a factor is traced at: all of them, or low, centre and high of a numeric factor with more."""
    levels = pd.unique(values)
    if not pd.api.types.is_numeric_dtype(values) or len(levels) <= 3:
        return list(levels)
    counts = values.value_counts()
    middle = np.median(levels)
    ranked = sorted(levels, key=lambda v: (-counts[v], abs(v - middle)))
    return sorted(ranked[:3])


def _fitted_means(fit, data: pd.DataFrame, trace: str, name: str) -> pd.DataFrame:
    """Predicted response over ``name`` (x) at the trace levels, other factors at their centre."""
    def settings(factor, many: bool):
        factor = fit.factor(factor)
        if factor.categorical:
            return list(factor.levels)
        if many:
            return list(np.linspace(factor.low, factor.high, 5))
        return [factor.low, factor.center, factor.high]

    xs, traces = settings(name, True), settings(trace, False)
    grid = pd.DataFrame([(x, t) for t in traces for x in xs], columns=[name, trace])
    for factor in fit.factors:
        if factor.name not in (name, trace):
            grid[factor.name] = factor.levels[0] if factor.categorical else factor.center
    grid["fitted"] = fit.predict(grid)
    return grid.pivot(index=name, columns=trace, values="fitted")


def _label(level) -> str:
    return f"{level:.4g}" if isinstance(level, (float, np.floating)) else str(level)


def _plot_data(frame: pd.DataFrame, response: str, factors: Sequence[str]) -> pd.DataFrame:
    require_columns(frame, [response, *factors], "plot")
    data = frame[list(factors)].copy()
    data[response] = numeric_response(frame, response)
    return data.dropna(subset=[response])


def _positions(ax, levels: pd.Index) -> np.ndarray:
    """x positions of ``levels``: numeric values when there are many numeric levels, else 0, 1, 2, ...

    Labels are rounded to 4 significant digits and turned 45 degrees when they
    would not fit side by side.
    """
    if pd.api.types.is_numeric_dtype(levels) and len(levels) > MAX_LABELLED_LEVELS:
        return levels.to_numpy(dtype=float)
    positions = np.arange(len(levels), dtype=float)
    labels = [_label(level) for level in levels]
    crowded = len(levels) > 5 or sum(len(label) + 1 for label in labels) > 22
    ax.set_xticks(positions, labels, rotation=45 if crowded else 0, ha="right" if crowded else "center")
    ax.set_xlim(-0.4, len(levels) - 0.6)
    return positions
