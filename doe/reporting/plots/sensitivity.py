"""Bar chart of global sensitivity indices (Sobol S1/ST or Morris mu*/sigma) with their intervals."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ._common import PALETTE, new_figure, themed


@themed
def sensitivity_figure(indices: pd.DataFrame) -> Figure:
    """Bars per factor with bootstrap intervals, one panel per metric.

    Sobol tables: S1 and ST side by side. Morris tables: mu_star (with its
    interval) beside sigma, in the metric's unit.
    """
    sobol = {"S1", "ST"} <= set(indices.columns)
    bars = (("S1", "S1_conf"), ("ST", "ST_conf")) if sobol else (("mu_star", "mu_star_conf"), ("sigma", None))
    metrics = list(dict.fromkeys(indices["metric"]))
    fig = new_figure(7.0, 1.2 + 0.45 * indices["factor"].nunique() * len(metrics) + 0.6 * len(metrics))
    axes = fig.subplots(len(metrics), 1, squeeze=False)[:, 0]
    for ax, metric in zip(axes, metrics):
        rows = indices[indices["metric"] == metric]
        y = np.arange(len(rows))
        for k, (column, conf) in enumerate(bars):
            ax.barh(y + (k - 0.5) * 0.38, rows[column], height=0.36, label=column,
                    xerr=None if conf is None else rows[conf], capsize=3)
        ax.set_yticks(y, rows["factor"])
        ax.invert_yaxis()
        ax.axvline(0.0, color="0.3", linewidth=0.8)
        ax.set_title(metric, fontsize=10)
        if sobol:  # one scale for every panel: indices are shares of a variance
            ax.set_xlim(min(-0.05, float((rows.S1 - rows.S1_conf).min())),
                        max(1.05, float((rows.ST + rows.ST_conf).max())))
        ax.set_xlabel("Sobol index (bootstrap interval)" if sobol else f"{metric} per Morris step")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="upper right", ncols=2, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.35 / fig.get_figheight()))
    return fig


@themed
def sobol_convergence_figure(convergence: pd.DataFrame) -> Figure:
    """Each Sobol index against the base sample size N (log axis), its bootstrap interval shaded.

    One row of panels per metric: S1 on the left, ST on the right, one line
    per factor; the input is :func:`doe.uncertainty.convergence.sobol_convergence`.
    """
    metrics = list(dict.fromkeys(convergence["metric"]))
    figure = new_figure(9.0, min(2.3 * len(metrics) + 0.9, 8.0))
    axes = figure.subplots(len(metrics), 2, sharex=True, squeeze=False)
    for row, metric in enumerate(metrics):
        part = convergence[convergence["metric"] == metric]
        for col, index in enumerate(("S1", "ST")):
            ax = axes[row, col]
            for i, (factor, line) in enumerate(part.groupby("factor", sort=False)):
                n = line["n"].to_numpy(dtype=float)
                value, half = line[index].to_numpy(dtype=float), line[f"{index}_conf"].to_numpy(dtype=float)
                colour = PALETTE[i % len(PALETTE)]
                ax.plot(n, value, marker="o", markersize=3, color=colour, label=factor)
                ax.fill_between(n, value - half, value + half, color=colour, alpha=0.15, linewidth=0)
            ax.set_xscale("log", base=2)
            ax.axhline(0.0, color="0.5", linewidth=0.6)
            ax.set_title(f"{metric}: {index}", fontsize=9)
            ax.grid(True, linewidth=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("base sample size N (model runs N (D + 2))")
    axes[0, 1].legend(fontsize=7, loc="best")
    figure.suptitle("Convergence of the Sobol indices with N (95 % bootstrap intervals)", fontsize=10)
    figure.tight_layout()
    return figure
