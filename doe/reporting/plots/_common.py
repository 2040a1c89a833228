"""Shared pieces of the figures: the one theme, an Agg-backed Figure, probability axes, the factor legend."""

from __future__ import annotations

import functools
from typing import Callable, TypeVar

import matplotlib
import numpy as np
import seaborn as sns
from cycler import cycler
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from scipy import stats
from scipy.stats import mstats

#: seaborn's style, context and palette of every figure of the workbench (see :func:`figure_theme`).
THEME_STYLE, THEME_CONTEXT, THEME_PALETTE = "whitegrid", "notebook", "deep"
#: seaborn's notebook context scaled so that tick labels and legends are 10 pt, matplotlib's default, for
#: which the reports are laid out: a figure shrunk to fit A4 (to 70 %) keeps them at 7 pt (layout.MIN_PT).
THEME_FONT_SCALE = 10.0 / 11.0
#: The palette's colours, for artists that name a colour (``"C0"`` would be read at draw time, outside the theme).
PALETTE = tuple(sns.color_palette(THEME_PALETTE).as_hex())
BLUE, ORANGE, GREEN, RED = PALETTE[:4]
#: One font everywhere: DejaVu Sans ships with matplotlib, so a figure is the same bytes on every machine
#: (seaborn's list starts with Arial, found on some machines and not on others).
THEME_FONT = "DejaVu Sans"

_Make = TypeVar("_Make", bound=Callable[..., Figure])

#: Percent ticks of the normal and half-normal probability axes.
PERCENT_TICKS = (1, 5, 10, 20, 30, 50, 70, 80, 90, 95, 99)
HALF_PERCENT_TICKS = (0, 20, 40, 60, 70, 80, 85, 90, 95, 98)


def figure_theme() -> dict:
    """The rc settings of every figure: seaborn's ``whitegrid`` style, ``notebook`` context (fonts scaled by
    :data:`THEME_FONT_SCALE`) and ``deep`` palette, in :data:`THEME_FONT`.

    What ``seaborn.set_theme(style="whitegrid", context="notebook", palette="deep", font_scale=10 / 11)`` would
    set globally, as a dict for :func:`matplotlib.rc_context`, so that ``import doe`` leaves the user's
    matplotlib state alone.
    """
    return {**sns.axes_style(THEME_STYLE), **sns.plotting_context(THEME_CONTEXT, font_scale=THEME_FONT_SCALE),
            "axes.prop_cycle": cycler(color=list(PALETTE)), "patch.facecolor": PALETTE[0],
            "font.family": [THEME_FONT], "font.sans-serif": [THEME_FONT]}


def themed(make: _Make) -> _Make:
    """A figure function drawn under :func:`figure_theme`.

    matplotlib reads the rc settings when an artist is made (an axis makes its first tick with the axes, and
    the ticks added at draw time copy it), so the figure keeps the theme when it is saved outside it.
    """
    @functools.wraps(make)
    def draw(*args, **kwargs):
        with matplotlib.rc_context(figure_theme()):
            return make(*args, **kwargs)
    return draw  # type: ignore[return-value]


def new_figure(width: float, height: float, **kwargs) -> Figure:
    """A Figure on the Agg canvas, outside pyplot (no global state, never shown)."""
    figure = Figure(figsize=(width, height), **kwargs)
    FigureCanvasAgg(figure)
    return figure


def agg_figure(figure: Figure) -> Figure:
    """A Figure made by pyplot (seaborn's figure-level functions) taken out of pyplot onto the Agg canvas:
    pyplot no longer holds it (no window, garbage-collected with its last reference)."""
    import matplotlib.pyplot as plt

    plt.close(figure)
    FigureCanvasAgg(figure)
    return figure


def normal_scores(values) -> np.ndarray:
    """Normal quantiles of the plotting positions (i - 0.3) / (n + 0.4), in the order of ``values``."""
    positions = mstats.plotting_positions(np.asarray(values, dtype=float), alpha=0.3, beta=0.3)
    return stats.norm.ppf(np.asarray(positions))


def half_normal_scores(values) -> np.ndarray:
    """Half-normal quantiles of the plotting positions of ``|values|``, in the order of ``values``."""
    positions = mstats.plotting_positions(np.abs(np.asarray(values, dtype=float)), alpha=0.3, beta=0.3)
    return stats.norm.ppf(0.5 + 0.5 * np.asarray(positions))


def percent_axis(ax, half: bool = False) -> None:
    """Label the normal-score (or half-normal-score) y axis in percent."""
    percents = np.asarray(HALF_PERCENT_TICKS if half else PERCENT_TICKS, dtype=float) / 100.0
    scores = stats.norm.ppf(0.5 + 0.5 * percents) if half else stats.norm.ppf(percents)
    ax.set_yticks(scores, [f"{100 * p:g}" for p in percents])
    ax.set_ylabel("Percent")


def factor_legend(ax, factors) -> None:
    """Minitab's key beside an effects chart: letter and factor name."""
    lines = ["Factor  Name"] + [f"{f.letter:<7} {f.name}" for f in factors]
    ax.text(1.02, 1.0, "\n".join(lines), transform=ax.transAxes, va="top", ha="left", family="monospace",
            fontsize=7)


def annotated_heatmap(ax, values: np.ndarray, labels, annotations: np.ndarray | None, cmap, vmin: float,
                      vmax: float, colorbar_label: str, fontsize: float = 8.0) -> None:
    """``seaborn.heatmap`` of a square term-by-term matrix on ``ax``: every label shown, ``annotations`` (an
    array of numbers, NaN where a cell is left blank) printed to two decimals, a NaN cell in grey."""
    values = np.asarray(values, dtype=float)
    annotate = annotations is not None
    sns.heatmap(values, ax=ax, cmap=cmap, vmin=vmin, vmax=vmax, square=True, linewidths=0.5, linecolor="white",
                annot=np.asarray(annotations, dtype=float) if annotate else False,
                fmt=".2f", annot_kws={"fontsize": 7}, xticklabels=list(labels), yticklabels=list(labels),
                cbar_kws={"label": colorbar_label, "fraction": 0.046, "pad": 0.04})
    if annotate:  # seaborn writes "nan" in an unmasked cell left blank
        for text in list(ax.texts):
            if text.get_text() == "nan":
                text.remove()
    ax.set_facecolor("0.8")
    ax.grid(False)
    ax.tick_params(axis="x", labelrotation=90, labelsize=fontsize)
    ax.tick_params(axis="y", labelrotation=0, labelsize=fontsize)
