"""Contour and surface plots of a fitted model over two factors, the others held."""

from __future__ import annotations

from typing import Mapping

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ...analysis.equation import categorical_levels
from ...analysis.model import FittedModel
from ...errors import DoeInputError
from ._common import BLUE, RED, new_figure, themed


def response_grid(fit: FittedModel, x: str, y: str, hold: Mapping[str, object] | None = None,
                  n_grid: int = 50) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict]:
    """Predicted response (in its own units) on a grid over two continuous factors across the design.

    Parameters
    ----------
    fit : FittedModel
    x, y : str
        Two different continuous factors (names or letters).
    hold : mapping, optional
        Values of the other factors: natural units, or levels. Default:
        continuous factors at their centre, categorical ones at their first level.
    n_grid : int
        Points per axis.

    Returns
    -------
    X, Y, Z : ndarray, shape (n_grid, n_grid)
    held : dict
        The values the other factors were held at.
    """
    fx, fy = fit.factor(x), fit.factor(y)
    if fx is fy or fx.categorical or fy.categorical:
        raise DoeInputError(f"contour and surface plots need two different continuous factors, not {x!r} "
                            f"and {y!r}")
    hold = {fit.factor(name).name: value for name, value in (hold or {}).items()}
    held = categorical_levels(fit, {k: v for k, v in hold.items() if fit.factor(k).categorical})
    for factor in fit.factors:
        if not factor.categorical and factor not in (fx, fy):
            value = hold.get(factor.name, factor.center)
            try:
                held[factor.name] = float(value)
            except (TypeError, ValueError):
                raise DoeInputError(f"hold value of {factor.name!r} must be a number, not {value!r}") from None
    held = {factor.name: held[factor.name] for factor in fit.factors if factor.name in held}
    # The design's region: from the lowest to the highest setting (a CCD's axial points lie beyond -1..+1).
    span = {f.name: (min(f.low, float(fit.data[f.name].min())), max(f.high, float(fit.data[f.name].max())))
            for f in (fx, fy)}
    X, Y = np.meshgrid(np.linspace(*span[fx.name], n_grid), np.linspace(*span[fy.name], n_grid))
    settings = pd.DataFrame({fx.name: X.ravel(), fy.name: Y.ravel(),
                             **{name: [value] * X.size for name, value in held.items()}})
    return X, Y, fit.to_response_scale(fit.predict(settings)).reshape(X.shape), held


@themed
def contour_plot(fit: FittedModel, x: str, y: str, hold: Mapping[str, object] | None = None,
                 n_grid: int = 50, levels: int = 10, marks=()) -> Figure:
    """Filled contours of the fitted response over factors ``x`` and ``y``, with the design points.

    ``marks`` are points to mark on the contours, ``(x, y, label)`` in
    natural units (an optimum, a stationary point).

    Returns
    -------
    Figure
        One axes with filled contours and a colour bar.
    """
    X, Y, Z, held = response_grid(fit, x, y, hold, n_grid)
    figure = new_figure(6.4, 5.0)
    ax = figure.add_subplot()
    filled = ax.contourf(X, Y, Z, levels=levels, cmap="viridis")
    lines = ax.contour(X, Y, Z, levels=filled.levels, colors="k", linewidths=0.4)
    ax.clabel(lines, fontsize=7, fmt="%.4g")
    figure.colorbar(filled, ax=ax, label=fit.response)
    fx, fy = fit.factor(x), fit.factor(y)
    ax.scatter(fit.data[fx.name], fit.data[fy.name], s=10, color="white", edgecolor="k", linewidth=0.5,
               label="runs", zorder=3)
    for mark_x, mark_y, label in marks:
        ax.scatter([mark_x], [mark_y], marker="*", s=160, color=RED, edgecolor="k", linewidth=0.6, zorder=4,
                   label=label)
    if marks:
        ax.legend(fontsize=7, loc="upper right", framealpha=0.9)
    ax.set_xlim(fx.low, fx.high)
    ax.set_ylim(fy.low, fy.high)
    ax.set_xlabel(fx.name)
    ax.set_ylabel(fy.name)
    ax.set_title(f"Contour Plot of {fit.response} vs {fy.name}, {fx.name}{_held_text(held)}", fontsize=9)
    figure.tight_layout()
    return figure


@themed
def surface_plot(fit: FittedModel, x: str, y: str, hold: Mapping[str, object] | None = None,
                 n_grid: int = 30) -> Figure:
    """3-D surface of the fitted response over factors ``x`` and ``y``.

    Returns
    -------
    Figure
        One 3-D axes.
    """
    X, Y, Z, held = response_grid(fit, x, y, hold, n_grid)
    figure = new_figure(6.4, 5.0)
    ax = figure.add_subplot(projection="3d")
    ax.plot_surface(X, Y, Z, cmap="viridis", linewidth=0, antialiased=True)
    fx, fy = fit.factor(x), fit.factor(y)
    ax.set_xlabel(fx.name)
    ax.set_ylabel(fy.name)
    ax.set_zlabel(fit.response)
    ax.set_title(f"Surface Plot of {fit.response} vs {fy.name}, {fx.name}{_held_text(held)}", fontsize=9)
    return figure


def _held_text(held: dict) -> str:
    if not held:
        return ""
    return "\nhold values: " + ", ".join(f"{name} = {value:g}" if isinstance(value, float) else
                                         f"{name} = {value}" for name, value in held.items())


@themed
def parity_plot(fit: FittedModel, confirmations: pd.DataFrame | None = None) -> Figure:
    """Fitted (predicted) against simulated response of every run, with the 1:1 line.

    ``confirmations`` (columns ``predicted`` and ``simulated``) adds the
    solver's confirmation runs at settings the model chose (an optimum), the
    fairest test of the model where it is used.

    Both axes are on the response's own scale: a Box-Cox fit's fitted values are back-transformed
    (:meth:`doe.analysis.model.FittedModel.to_response_scale`), so that they stand beside the simulated
    values they predict; its R-sq, which belongs to the transformed scale, is named so.

    Returns
    -------
    Figure
        One square axes; the title gives R-sq and the largest relative miss.
    """
    observed = fit.observed
    fitted = fit.to_response_scale(np.asarray(fit.results.fittedvalues, dtype=float))
    figure = new_figure(5.2, 5.0)
    ax = figure.add_subplot()
    ax.scatter(observed, fitted, s=16, color=BLUE, label="design runs", zorder=3)
    values = [observed, fitted]
    if confirmations is not None and len(confirmations):
        ax.scatter(confirmations["simulated"], confirmations["predicted"], marker="*", s=110, color=RED,
                   edgecolor="k", linewidth=0.5, label="confirmation runs", zorder=4)
        values += [confirmations["simulated"].to_numpy(dtype=float), confirmations["predicted"].to_numpy(dtype=float)]
    low, high = float(np.min(np.concatenate(values))), float(np.max(np.concatenate(values)))
    pad = 0.05 * (high - low or 1.0)
    ax.plot([low - pad, high + pad], [low - pad, high + pad], color="0.4", linewidth=0.9, label="1:1")
    ax.set_xlim(low - pad, high + pad)
    ax.set_ylim(low - pad, high + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(f"simulated {fit.response}")
    ax.set_ylabel(f"predicted {fit.response}")
    miss = np.max(np.abs(fitted - observed) / np.abs(observed))
    scale = "" if fit.boxcox_lambda is None else f" (of {fit.response_label})"
    ax.set_title(f"Predicted vs simulated {fit.response}\nR-sq{scale} = {100 * fit.results.rsquared:.2f} %, largest "
                 f"relative miss {100 * miss:.2g} %", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    figure.tight_layout()
    return figure
