"""Effects charts: Pareto, normal and half-normal plots, judged as Minitab judges them.

With error degrees of freedom the charts show standardized effects (t-values)
against the t critical value; a saturated design shows the effects against
Lenth's margin of error (see :mod:`doe.analysis.effects`).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ...analysis.effects import plotted_effects
from ...analysis.model import FittedModel
from ._common import BLUE, RED, factor_legend, half_normal_scores, new_figure, normal_scores, percent_axis, themed

SIGNIFICANT_COLOR, OTHER_COLOR = RED, BLUE


@themed
def pareto_chart(fit: FittedModel, alpha: float = 0.05) -> Figure:
    """Horizontal bars of |standardized effect| (or |effect|), largest on top, with the critical line.

    Parameters
    ----------
    fit : FittedModel
    alpha : float
        Significance level of the reference line.

    Returns
    -------
    Figure
        One axes; one bar per term; the reference line is labelled with its value.
    """
    effects = plotted_effects(fit, alpha)
    table = effects.table.assign(size=effects.table["Value"].abs()).sort_values("size", kind="stable")
    figure = new_figure(7.0, 1.6 + 0.28 * len(table))
    ax = figure.add_subplot()
    ax.barh(table["Term"], table["size"], color=np.where(table["Significant"], SIGNIFICANT_COLOR, OTHER_COLOR))
    ax.axvline(effects.critical, color=RED, linestyle="--", linewidth=1.0)
    ax.annotate(f"{effects.critical:.4g}", (effects.critical, 0.0), xycoords=("data", "axes fraction"),
                xytext=(3, 3), textcoords="offset points", color=RED, fontsize=8)
    ax.set_xlabel(effects.label)
    ax.set_ylabel("Term")
    kind = "Standardized Effects" if effects.standardized else "Effects"
    subtitle = (f"t critical value, alpha = {alpha:g}" if effects.standardized else
                f"Lenth's PSE = {effects.lenth.pse:.4g}, ME = {effects.lenth.me:.4g}, alpha = {alpha:g}")
    ax.set_title(f"Pareto Chart of the {kind}\n(response is {fit.response}; {subtitle})", fontsize=10)
    factor_legend(ax, fit.factors)
    figure.tight_layout()
    return figure


@themed
def normal_effects_plot(fit: FittedModel, alpha: float = 0.05) -> Figure:
    """Normal probability plot of the effects; significant ones in red and labelled."""
    return _probability_plot(fit, alpha, half=False)


@themed
def half_normal_effects_plot(fit: FittedModel, alpha: float = 0.05) -> Figure:
    """Half-normal probability plot of |effects|; significant ones in red and labelled."""
    return _probability_plot(fit, alpha, half=True)


def _probability_plot(fit: FittedModel, alpha: float, half: bool) -> Figure:
    effects = plotted_effects(fit, alpha)
    values = effects.table["Value"].to_numpy(dtype=float)
    x = np.abs(values) if half else values
    scores = half_normal_scores(values) if half else normal_scores(values)
    significant = effects.table["Significant"].to_numpy(dtype=bool)
    figure = new_figure(7.0, 5.0)
    ax = figure.add_subplot()
    ax.scatter(x[~significant], scores[~significant], color=OTHER_COLOR, label="Not significant", zorder=3)
    ax.scatter(x[significant], scores[significant], color=SIGNIFICANT_COLOR, marker="s", label="Significant",
               zorder=3)
    for term, xi, yi in zip(effects.table["Term"][significant], x[significant], scores[significant]):
        ax.annotate(term, (xi, yi), xytext=(4, 2), textcoords="offset points", fontsize=8)
    line = np.linspace(min(scores.min(), 0.0), scores.max(), 50)
    ax.plot(effects.scale * line, line, color="0.4", linewidth=1.0)  # all effects null: N(0, scale)
    percent_axis(ax, half)
    magnitude = "Absolute " if half else ""
    ax.set_xlabel(f"{magnitude}{effects.label}")
    kind = "Standardized Effects" if effects.standardized else "Effects"
    ax.set_title(f"{'Half ' if half else ''}Normal Plot of the {kind}\n(response is {fit.response}, "
                 f"alpha = {alpha:g})", fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    factor_legend(ax, fit.factors)
    figure.tight_layout()
    return figure
