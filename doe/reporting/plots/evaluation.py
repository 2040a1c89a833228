"""Figures of a design evaluation (:mod:`doe.experiment.evaluate`): the correlation map and the FDS plot."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ._common import annotated_heatmap, new_figure, themed

#: Terms up to which the correlation map prints each |r| in its cell.
MAX_ANNOTATED_TERMS = 16


@themed
def correlation_map(correlations: pd.DataFrame, title: str = "Absolute correlations of the model and alias terms"):
    """JMP's colour map on correlations (``seaborn.heatmap``): |r| between every pair of term columns, white 0
    to dark 1.

    ``correlations`` is :attr:`DesignEvaluation.correlations` (a ``Term`` column, then one column per term);
    a blank cell (a constant column) is grey.
    """
    labels = correlations["Term"].tolist()
    values = correlations.drop(columns="Term").to_numpy(dtype=float)
    size = max(4.0, min(11.0, 0.32 * len(labels) + 2.0))
    figure = new_figure(size + 1.2, size)
    ax = figure.add_subplot(1, 1, 1)
    annotations = None
    if len(labels) <= MAX_ANNOTATED_TERMS:  # off the diagonal, |r| of at least 0.005 (0.00 is left blank)
        shown = np.isfinite(values) & ~np.eye(len(labels), dtype=bool) & (np.nan_to_num(values) >= 0.005)
        annotations = np.where(shown, values, np.nan)
    annotated_heatmap(ax, values, labels, annotations, cmap="Blues", vmin=0.0, vmax=1.0, colorbar_label="|r|",
                      fontsize=8 if len(labels) <= 30 else 7)
    ax.set_title(title, fontsize=10)
    figure.tight_layout()
    return figure


@themed
def fds_plot(curves: dict[str, pd.DataFrame], title: str = "Fraction of design space"):
    """Scaled prediction variance against the fraction of the region with at most that SPV (Zahran,
    Anderson-Cook and Myers, Journal of Quality Technology 35, 2003); one curve per design."""
    figure = new_figure(6.5, 4.5)
    ax = figure.add_subplot(1, 1, 1)
    for label, fds in curves.items():
        ax.plot(fds["Fraction"], fds["SPV"], label=label, linewidth=1.6)
    ax.set_xlim(0, 1)
    ax.set_xlabel("Fraction of design space")
    ax.set_ylabel("Scaled prediction variance N f'(X'X)^-1 f")
    ax.grid(True, alpha=0.3)
    if len(curves) > 1:
        ax.legend(fontsize=8)
    ax.set_title(title, fontsize=10)
    figure.tight_layout()
    return figure
