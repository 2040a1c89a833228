"""The cubic Hermite interpolant of ``|H|^2`` over the last grid step before a band edge, element-wise.

One source for :func:`doe.response.metrics._hidden_edge_maxima` (numpy arrays) and its compiled
counterpart in :mod:`doe.response._numba_peaks` (scalars), like :mod:`doe.response._recursion`.
Imports nothing (a leaf).
"""

from __future__ import annotations


def edge_step_slope(x_next, s_next, g_next, x_edge, s_edge, g_edge):
    """The slope ``dp/dt = a + b t + q t^2`` of the cubic Hermite interpolant ``p`` of ``|H|^2`` over one grid step.

    ``s``, ``g``: value and slope (d/dw) of ``|H|^2`` at ``x_next`` and ``x_edge`` (rad/s); along
    ``t = (w - x_next) / (x_edge - x_next)``, 0 at the neighbour and 1 at the edge. Returns
    ``(span, a, b, q, discriminant)``: the step ``x_edge - x_next``, the coefficients and ``b^2 - 4 a q``
    (``p`` turns within the step where that is positive and a root lies in ``0 < t < 1``).
    """
    span = x_edge - x_next
    slope_next, slope_edge, rise = g_next * span, g_edge * span, s_edge - s_next
    a = slope_next
    b = 6.0 * rise - 4.0 * slope_next - 2.0 * slope_edge
    q = 3.0 * (slope_next + slope_edge - 2.0 * rise)
    return span, a, b, q, b * b - 4.0 * a * q
