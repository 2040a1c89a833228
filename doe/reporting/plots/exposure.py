"""The weighted acceleration of a record and its running r.m.s. (ISO 2631-1), one or more locations."""

from __future__ import annotations

from typing import Mapping

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

from ._common import BLUE, ORANGE, new_figure, themed

#: Points drawn per trace at most: longer signals are drawn as their min/max envelope per bin.
MAX_POINTS = 4000


def _envelope(time_s: np.ndarray, values: np.ndarray, points: int = MAX_POINTS):
    """``(time, low, high)`` per bin of a long trace (every sample in some bin), or the trace itself."""
    if values.size <= points:
        return time_s, values, values
    starts = np.linspace(0, values.size, points + 1).astype(int)[:-1]
    return time_s[starts], np.minimum.reduceat(values, starts), np.maximum.reduceat(values, starts)


@themed
def exposure_figure(fs_hz: float, weighted: Mapping[str, np.ndarray], running_rms: Mapping[str, np.ndarray],
                    a_w: Mapping[str, float], mtvv: Mapping[str, float], title: str = "") -> Figure:
    """Two panels over time: the weighted acceleration (envelope) and the 1-s running r.m.s. with a_w and MTVV.

    Each mapping is keyed by location (``floor``, ``seat_surface``); element
    ``i`` of a running r.m.s. belongs to the window ending at sample
    ``len(weighted) - len(running_rms) + i``.
    """
    figure = new_figure(8.0, 5.5)
    top, bottom = figure.subplots(2, 1, sharex=True)
    for (location, signal_m_s2), colour in zip(weighted.items(), ("0.35", BLUE, ORANGE)):
        time_s = np.arange(signal_m_s2.size) / fs_hz
        t, low, high = _envelope(time_s, signal_m_s2)
        top.fill_between(t, low, high, color=colour, alpha=0.6, linewidth=0.4, label=location)
        rms = running_rms[location]
        offset = signal_m_s2.size - rms.size
        t_rms, low, high = _envelope(time_s[offset:], rms)
        bottom.plot(t_rms, high, color=colour, linewidth=0.9, label=f"{location}: running r.m.s. (1 s)")
        bottom.axhline(a_w[location], color=colour, linestyle="--", linewidth=0.8,
                       label=f"{location}: a_w = {a_w[location]:.3g} m/s²")
        bottom.plot(t_rms[int(np.argmax(high))], mtvv[location], marker="v", color=colour, linestyle="none",
                    label=f"{location}: MTVV = {mtvv[location]:.3g} m/s²")
    top.set_ylabel("weighted acceleration (m/s²)", fontsize=9)
    top.legend(fontsize=7, loc="upper right")
    bottom.set_ylabel("running r.m.s. (m/s²)", fontsize=9)
    bottom.set_xlabel("time (s)", fontsize=9)
    bottom.legend(fontsize=7, loc="upper right")
    for ax in (top, bottom):
        ax.tick_params(labelsize=8)
        ax.grid(alpha=0.3)
    if title:
        figure.suptitle(title, fontsize=10)
    figure.tight_layout()
    return figure


@themed
def seat_transmissibility_figure(freq_hz: np.ndarray, curves: Mapping[str, np.ndarray], floor_weighted_psd=None,
                                 title: str = "") -> Figure:
    """|T(f)| floor to seat surface, one line per curve label, with the Wk-weighted floor PSD shaded behind.

    ``curves`` maps a label to ``|T|`` on ``freq_hz``; ``floor_weighted_psd``
    (same grid, (m/s^2)^2/Hz) is drawn on a second axis, scaled to its peak.
    """
    figure = new_figure(7.0, 4.2)
    ax = figure.subplots()
    if floor_weighted_psd is not None:
        shade = ax.twinx()
        shade.fill_between(freq_hz, 0, floor_weighted_psd, color="0.85", label="floor PSD, Wk-weighted")
        shade.set_ylim(bottom=0)
        shade.set_ylabel("weighted floor PSD ((m/s²)²/Hz)", fontsize=8)
        shade.tick_params(labelsize=7)
        ax.set_zorder(shade.get_zorder() + 1)
        ax.patch.set_visible(False)
    for label, magnitude in curves.items():
        ax.plot(freq_hz, magnitude, linewidth=1.2, label=label)
    ax.axhline(1.0, color="0.3", linewidth=0.7, linestyle=":")
    ax.set_xscale("log")
    # Plain tick labels: the exponents of 10^n labels are set below 7 pt.
    ticks = [f for f in (0.5, 1, 2, 5, 10, 20, 50, 100) if freq_hz.min() <= f <= freq_hz.max()]
    ax.set_xticks(ticks, [f"{f:g}" for f in ticks])
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("frequency (Hz)", fontsize=9)
    ax.set_ylabel("|seat surface / floor|", fontsize=9)
    ax.tick_params(labelsize=8)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="upper left")
    if title:
        ax.set_title(title, fontsize=10)
    figure.tight_layout()
    return figure
