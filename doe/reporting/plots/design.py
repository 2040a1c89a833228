"""Figures of a design's factor settings: the pair plot of the runs and the correlations of the factor columns.

An orthogonal design shows a grid of points in every pair panel and zeros off the diagonal of the heat map;
a space-filling or optimal design shows how evenly its runs cover each pair of factors, and how far its columns
are from orthogonal (the correlation of two columns is unchanged by the -1..+1 coding, so natural units do).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd
import seaborn as sns
from matplotlib.figure import Figure

from ...analysis.factors import require_columns
from ...errors import DoeInputError
from ._common import BLUE, agg_figure, annotated_heatmap, new_figure, themed

#: Width of a design pair plot (inches), whatever the number of factors.
PAIR_PLOT_WIDTH_IN = 7.0


def factor_correlations(design: pd.DataFrame, factors: Sequence[str]) -> np.ndarray:
    """Pearson correlations between the factor columns of ``design`` (``numpy.corrcoef`` of the columns; NaN
    for a column that does not vary)."""
    values = _factor_values(design, factors)
    spread = values.std(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.corrcoef(values, rowvar=False) if len(values) > 1 else np.full((len(factors),) * 2, np.nan)
    r = np.atleast_2d(r)
    r[spread == 0, :] = np.nan
    r[:, spread == 0] = np.nan
    return r


@themed
def design_pair_plot(design: pd.DataFrame, factors: Sequence[str], title: str = "Design: runs in each pair of "
                     "factors") -> Figure:
    """``seaborn.pairplot`` of the factor columns: every pair of factors as a scatter of the runs (lower
    triangle), each factor's levels as a histogram on the diagonal."""
    factors = list(factors)
    _factor_values(design, factors)
    if len(factors) < 2:
        raise DoeInputError(f"a pair plot needs at least two numeric factors; got {factors}")
    grid = sns.pairplot(design.loc[:, factors].astype(float), corner=True, diag_kind="hist",
                        height=PAIR_PLOT_WIDTH_IN / len(factors),
                        plot_kws={"s": 22, "color": BLUE, "edgecolor": "white", "linewidth": 0.4},
                        diag_kws={"color": BLUE, "bins": 11})
    figure = agg_figure(grid.figure)
    figure.suptitle(f"{title} ({len(design)} runs)", fontsize=10)
    figure.tight_layout()
    return figure


@themed
def design_correlation_map(design: pd.DataFrame, factors: Sequence[str],
                           title: str = "Design: correlations between the factor columns") -> Figure:
    """``seaborn.heatmap`` of :func:`factor_correlations`, each r printed in its cell; -1 blue to +1 red."""
    factors = list(factors)
    r = factor_correlations(design, factors)
    size = max(3.5, min(8.0, 0.55 * len(factors) + 2.0))
    figure = new_figure(size + 1.0, size)
    ax = figure.add_subplot(1, 1, 1)
    annotated_heatmap(ax, r, factors, np.round(r, 2) + 0.0, cmap="vlag", vmin=-1.0, vmax=1.0,
                      colorbar_label="r")  # + 0.0: no "-0.00" for a correlation of -1e-17
    ax.set_title(title, fontsize=10)
    figure.tight_layout()
    return figure


def _factor_values(design: pd.DataFrame, factors: Sequence[str]) -> np.ndarray:
    require_columns(design, list(factors), "factor")
    values = design.loc[:, list(factors)].apply(pd.to_numeric, errors="coerce").to_numpy(dtype=float)
    bad = ~np.isfinite(values)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise DoeInputError(f"the design: factor {factors[col]!r} has a non-numeric or missing value "
                            f"{design.iloc[row][factors[col]]!r} in row {row + 1}")
    return values
