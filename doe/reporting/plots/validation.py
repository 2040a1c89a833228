"""The model against people: |STHT| and |AM| / static mass over a target, and calibration residuals."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ...analysis.factors import require_columns
from ._common import ORANGE, PALETTE, new_figure, themed


@themed
def validation_figure(panels: dict, target_curves: pd.DataFrame, target_label: str, band_hz,
                      title: str | None = None) -> Figure:
    """Every body's |STHT| and |AM| / static mass over the target mean, its bounds and the measured AM band.

    Parameters
    ----------
    panels : dict
        Row label (a preset) -> tidy curves ``subject, freq_hz, stht_mag, am_norm``
        (:func:`doe.validation.validate.validation_curves`); one row of two axes each.
    target_curves : DataFrame
        ``quantity, freq_hz, mean, lower, upper`` (:func:`doe.validation.validate.target_frame`).
    target_label : str
        Legend name of the target (with its status).
    band_hz : (float, float)
        Measured AM peak band, shaded on the AM axes.
    """
    rows = len(panels)
    figure = new_figure(9.0, 2.9 * rows + 0.6)
    axes = figure.subplots(rows, 2, squeeze=False, sharex=True)
    for row, (label, curves) in enumerate(panels.items()):
        require_columns(curves, ["subject", "freq_hz", "stht_mag", "am_norm"], "validation-curve")
        for column, ax, quantity in (("stht_mag", axes[row, 0], "stht"), ("am_norm", axes[row, 1], "am_norm")):
            for subject, curve in curves.groupby("subject", sort=False):
                ax.plot(curve.freq_hz, curve[column], linewidth=0.9, alpha=0.8, label=str(subject))
            reference = target_curves[target_curves.quantity == quantity]
            if len(reference):
                if reference.lower.notna().any():
                    ax.fill_between(reference.freq_hz, reference.lower, reference.upper, color="0.6", alpha=0.35,
                                    label=f"{target_label} bounds")
                ax.plot(reference.freq_hz, reference["mean"], color="black", linewidth=2.2,
                        label=f"{target_label} mean")
            ax.set_xscale("log")
            ax.grid(True, linewidth=0.3, which="both")
        axes[row, 1].axvspan(*band_hz, color=ORANGE, alpha=0.2,
                             label=f"measured AM peak {band_hz[0]:g}-{band_hz[1]:g} Hz")
        axes[row, 0].set_ylabel(f"{label}\n|STHT| (-)", fontsize=8)
        axes[row, 1].set_ylabel("|AM| / static mass (-)", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("Frequency (Hz)")
    axes[0, 0].legend(fontsize=7, ncols=2)
    subjects = {str(s) for curves in panels.values() for s in curves.subject.unique()}
    handles, labels = axes[0, 1].get_legend_handles_labels()
    references = [(h, lab) for h, lab in zip(handles, labels) if lab not in subjects]
    axes[0, 1].legend(*zip(*references), fontsize=7)
    if title:
        figure.suptitle(title, fontsize=10)
    figure.tight_layout()
    return figure


@themed
def calibration_figure(residuals: pd.DataFrame, title: str | None = None) -> Figure:
    """Residuals against frequency before (dashed) and after (solid) a fit, one axes per quantity and part.

    ``residuals``: ``subject, quantity, part, freq_hz, before, after``
    (:attr:`doe.validation.calibrate.CalibrationResult.residuals`).
    """
    require_columns(residuals, ["subject", "quantity", "part", "freq_hz", "before", "after"], "residual")
    keys = list(dict.fromkeys(zip(residuals.quantity, residuals.part)))
    figure = new_figure(8.0, 2.6 * len(keys) + 0.6)
    axes = figure.subplots(len(keys), 1, squeeze=False, sharex=True)[:, 0]
    colours = {s: PALETTE[i % len(PALETTE)] for i, s in enumerate(dict.fromkeys(residuals.subject))}
    for ax, (quantity, part) in zip(axes, keys):
        block = residuals[(residuals.quantity == quantity) & (residuals.part == part)]
        for subject, curve in block.groupby("subject", sort=False):
            ax.plot(curve.freq_hz, curve.before, linestyle="--", linewidth=0.8, color=colours[subject], alpha=0.6)
            ax.plot(curve.freq_hz, curve.after, linewidth=1.1, color=colours[subject], label=str(subject))
        ax.axhline(0.0, color="black", linewidth=0.6)
        unit = "" if quantity == "stht" else " / static mass"
        ax.set_ylabel(f"{quantity} {part}\nresidual{unit}", fontsize=8)
        ax.set_xscale("log")
        ax.grid(True, linewidth=0.3, which="both")
        spread = np.nanmax(np.abs(block[["before", "after"]].to_numpy())) if len(block) else 1.0
        ax.set_ylim(-1.05 * spread, 1.05 * spread)
    axes[-1].set_xlabel("Frequency (Hz)")
    axes[0].legend(fontsize=7, ncols=3, title="after (solid); before (dashed)", title_fontsize=7)
    if title:
        figure.suptitle(title, fontsize=10)
    figure.tight_layout()
    return figure
