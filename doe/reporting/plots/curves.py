"""Response-curve families against frequency, like the paper's Figures 5-11.

The input is the tidy table of :func:`doe.response.frf.frf_table`: ``freq_hz`` and the
magnitude and phase of STHT, apparent mass (AM) and driving-point mechanical
impedance (DPMI), plus a grouping column (a subject, or a condition such as
a K4 or damping scale). One line per group.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ...analysis.factors import require_columns
from ...errors import DoeInputError
from ._common import PALETTE, new_figure, themed

#: Quantity -> (magnitude column, phase column, magnitude axis label).
QUANTITIES = {
    "stht": ("stht_mag", "stht_phase_deg", "STHT |a_head / a_seat| (-)"),
    "am": ("am_mag_kg", "am_phase_deg", "Apparent mass (kg)"),
    "dpmi": ("dpmi_mag_N_s_m", "dpmi_phase_deg", "DPMI (N s/m)"),
}


#: Line styles of the levels of ``style_by``, lowest first (the paper's -50 %, actual, +50 %).
LEVEL_STYLES = ("--", "-", ":", "-.")


@themed
def response_curves(table: pd.DataFrame, group: str = "subject", quantities: Sequence[str] = ("stht", "am", "dpmi"),
                    phase: bool = True, title: str | None = None, log_frequency: bool = False,
                    color_by: str | None = None, style_by: str | None = None) -> Figure:
    """Magnitude (and unwrapped phase) of STHT, AM and DPMI against frequency, one line per group.

    Parameters
    ----------
    table : DataFrame
        Tidy: ``freq_hz`` (Hz), the columns of :data:`QUANTITIES` asked for,
        and ``group`` (or ``color_by`` and ``style_by``).
    group : str
        Column whose values label the lines (``subject``, ``k4_scale``, ...).
    quantities : sequence of {"stht", "am", "dpmi"}
        One row of axes each, in this order.
    phase : bool
        Add a phase column of axes (degrees, unwrapped along each curve so it
        never jumps by 360 degrees).
    title : str, optional
    log_frequency : bool
        Logarithmic frequency axis.
    color_by, style_by : str, optional
        Given together, they replace ``group``: colour tells the values of
        ``color_by`` apart (a subject), line style the levels of ``style_by``
        (a K4 or damping scale, lowest dashed, :data:`LEVEL_STYLES`), with one
        legend for each, as in the paper's Figures 6-11.

    Returns
    -------
    Figure
        ``len(quantities)`` rows by 1 (magnitude) or 2 (magnitude, phase) axes.
    """
    unknown = [q for q in quantities if q not in QUANTITIES]
    if unknown or not quantities:
        raise DoeInputError(f"unknown response quantity {unknown[0] if unknown else ''!r}; choose from "
                            f"{', '.join(QUANTITIES)}")
    if (color_by is None) != (style_by is None):
        raise DoeInputError("response curves: give color_by and style_by together, or neither")
    keys = [color_by, style_by] if color_by is not None else [group]
    needed = ["freq_hz", *keys] + [QUANTITIES[q][0] for q in quantities]
    needed += [QUANTITIES[q][1] for q in quantities] if phase else []
    require_columns(table, needed, "response-curve")
    ncols = 2 if phase else 1
    figure = new_figure(5.0 * ncols + (1.8 if style_by else 0.6), 2.3 * len(quantities) + 1.0)
    axes = figure.subplots(len(quantities), ncols, sharex=True, squeeze=False)
    colors = {value: PALETTE[i % len(PALETTE)] for i, value in enumerate(dict.fromkeys(table[keys[0]]))}
    styles = ({value: LEVEL_STYLES[i % len(LEVEL_STYLES)] for i, value in enumerate(sorted(table[style_by].unique()))}
              if style_by is not None else {})
    for row, quantity in enumerate(quantities):
        magnitude, phase_column, label = QUANTITIES[quantity]
        columns = [(axes[row, 0], magnitude, label, False)]
        if phase:
            columns.append((axes[row, 1], phase_column, f"{quantity.upper()} phase (deg, unwrapped)", True))
        for ax, column, ylabel, is_phase in columns:
            for name, curve in table.groupby(keys, sort=False):
                curve = curve.sort_values("freq_hz")
                values = curve[column].to_numpy(dtype=float)
                if is_phase:
                    values = np.rad2deg(np.unwrap(np.deg2rad(values)))
                name = name if isinstance(name, tuple) else (name,)
                style = {"color": colors[name[0]], "linestyle": styles[name[1]]} if style_by else {}
                ax.plot(curve["freq_hz"], values, label=" ".join(map(str, name)), linewidth=1.2, **style)
            ax.set_ylabel(ylabel)
            ax.grid(True, linewidth=0.3)
            if log_frequency:
                ax.set_xscale("log")
    for ax in axes[-1]:
        ax.set_xlabel("Frequency (Hz)")
    if style_by is None:
        axes[0, 0].legend(title=group, fontsize=7, title_fontsize=7, ncols=2 if table[group].nunique() > 5 else 1)
    else:
        _two_legends(axes[0, 0], color_by, colors, style_by, styles)
    if title:
        figure.suptitle(title, fontsize=10)
    figure.tight_layout()
    return figure


def _two_legends(ax, color_by: str, colors: dict, style_by: str, styles: dict) -> None:
    """One legend for the colours (subjects), one for the line styles (levels)."""
    color_handles = [Line2D([], [], color=c, linewidth=1.5, label=str(v)) for v, c in colors.items()]
    style_handles = [Line2D([], [], color="0.2", linestyle=s, linewidth=1.2, label=f"{v:g}" if isinstance(
        v, (float, np.floating)) else str(v)) for v, s in styles.items()]
    first = ax.legend(handles=color_handles, title=color_by, fontsize=7, title_fontsize=7, loc="upper left",
                      bbox_to_anchor=(1.01, 1.0))
    ax.add_artist(first)
    ax.legend(handles=style_handles, title=style_by, fontsize=7, title_fontsize=7, loc="lower left",
              bbox_to_anchor=(1.01, 0.0))
