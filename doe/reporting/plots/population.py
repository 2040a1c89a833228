"""Histograms of metrics over a sampled population, with a frequency band shaded."""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd
import seaborn as sns
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from ...uncertainty.population import AM_PEAK_FREQUENCY_COLUMN, numeric_columns
from ._common import BLUE, ORANGE, new_figure, themed


@themed
def population_histograms(metrics: pd.DataFrame, columns: Sequence[str] | None = None,
                          band_hz: tuple[float, float] | None = None, bins: int = 60,
                          band_column: str = AM_PEAK_FREQUENCY_COLUMN) -> Figure:
    """One histogram per numeric metric column (``seaborn.histplot``, ``bins`` equal bins over the column's
    finite values); ``band_hz`` is shaded on the ``band_column`` panel."""
    columns = list(columns) if columns is not None else numeric_columns(metrics)
    ncols = 3 if len(columns) > 4 else max(1, len(columns))
    nrows = int(np.ceil(len(columns) / ncols))
    fig = new_figure(3.4 * ncols, 2.6 * nrows)
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    for ax, column in zip(axes, columns):
        values = metrics[column].to_numpy(dtype=float)
        sns.histplot(x=values[np.isfinite(values)], bins=bins, ax=ax, color=BLUE, alpha=0.8, linewidth=0)
        ax.yaxis.set_major_locator(MaxNLocator(integer=True, steps=[1, 2, 5, 10]))
        if band_hz is not None and column == band_column:
            ax.axvspan(*band_hz, color=ORANGE, alpha=0.25, label=f"band {band_hz[0]:g}-{band_hz[1]:g} Hz")
            ax.legend(fontsize=7)
        ax.set_xlabel(column, fontsize=9)
        ax.set_ylabel("persons", fontsize=9)
    for ax in axes[len(columns):]:
        ax.set_visible(False)
    fig.tight_layout()
    return fig
