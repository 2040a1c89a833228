"""The peak search of :mod:`doe.response.metrics` for chains, compiled: one pass per design.

A leaf like :mod:`doe.response._numba_kernels`, whose compiled jets it calls, and :mod:`doe.response._hermite`
(nothing above them).

:func:`doe.response.metrics._metrics_of_chunk` with numpy arrays makes a dozen passes over
temporaries of all the candidates of a block, and runs its Newton iteration as one numpy pass per
step over the candidates still active: that bookkeeping costs as much as the responses themselves.
Here each design is taken whole, in registers: its mode seeds and their brackets
(:func:`doe.response.metrics._mode_seeds`, :func:`~doe.response.metrics._seed_brackets`), the
candidates of its grid scan (:func:`~doe.response.metrics._grid_candidates`), the edge peaks and the
maxima hidden beside them (:func:`~doe.response.metrics._hidden_edge_maxima`), the Newton iteration
of every candidate (:func:`~doe.response.metrics._newton_maximise`) and the choice of the highest.
The steps, their order, their arithmetic and the order in which tied candidates win are those of
the numpy functions named (the reference: ``tests/test_metrics.py`` holds the two together), and the
responses and their slopes come from the same compiled jets, so both give the same numbers.
The tuning constants are passed in by :mod:`doe.response.metrics`, which owns them.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ._hermite import edge_step_slope
from ._numba_kernels import CACHE, _chain_jets, _squared_magnitude_jets

_edge_step_slope = numba.njit(cache=CACHE, error_model="numpy")(edge_step_slope)

_INF = np.inf


@numba.njit(cache=CACHE, error_model="numpy")
def _slope(m, k, c, w, which):
    """``|H|^2`` of response ``which`` and its two omega derivatives at ``w`` rad/s, one chain (the STHT product
    only for the STHT)."""
    return _squared_magnitude_jets(_chain_jets(m, k, c, w, which == 0), w, which)


@numba.njit(cache=CACHE, error_model="numpy")
def _newton(m, k, c, which, x, lo, hi, best_x, best_s, rel_tol, max_iter):
    """:func:`doe.response.metrics._newton_maximise` of one candidate: returns (w, |H|^2) of its peak."""
    peak_x, peak_s = best_x, best_s
    for _ in range(max_iter):
        value, slope, curvature = _slope(m, k, c, x, which)
        if value > best_s:
            best_s, best_x = value, x
        if slope > 0:
            lo = x
        if slope < 0:
            hi = x
        step = -slope / curvature if curvature < 0 else np.nan
        small = abs(step) <= rel_tol * x
        converged = small or slope == 0 or hi - lo <= rel_tol * x
        new_x = x + step
        if not (new_x >= lo and new_x <= hi):
            new_x = 0.5 * (lo + hi)
        if converged:
            peak_x = new_x if small else x
            peak_s = value
            break
        x = new_x
    if not peak_s >= best_s * (1.0 - 1e-14):
        return best_x, best_s
    return peak_x, peak_s


@numba.njit(cache=CACHE, error_model="numpy")
def _hidden_edge_maximum(x_far, x_next, s_next, g_next, x_edge, s_edge, g_edge):
    """:func:`doe.response.metrics._hidden_edge_maxima` of one edge: (found, start, lo, hi)."""
    span, a, b, q, discriminant = _edge_step_slope(x_next, s_next, g_next, x_edge, s_edge, g_edge)
    root = math.sqrt(max(discriminant, 0.0))
    t_max, t_min = (-b - root) / (2.0 * q), (-b + root) / (2.0 * q)
    dip = a > 0 and q > 0 and discriminant > 0 and t_max > 0 and t_min < 1
    if dip:
        x_min = x_next + t_min * span
        return True, x_next + t_max * span, min(x_next, x_min), max(x_next, x_min)
    return a < 0, x_next, min(x_far, x_next), max(x_far, x_next)


@numba.njit(cache=CACHE, error_model="numpy")
def _design_seeds(natural_freq_hz, damping_ratio, omega_grid, seed_ratio, seeds):
    """:func:`doe.response.metrics._mode_seeds` of one design into ``seeds`` rows (start, narrow lo, narrow
    hi, wide lo, wide hi); returns how many."""
    n_grid = omega_grid.shape[0]
    step = omega_grid[1] / omega_grid[0]
    count = 0
    for j in range(natural_freq_hz.shape[0]):
        zeta = damping_ratio[j]
        omega_d = 2.0 * np.pi * natural_freq_hz[j]
        omega_n = omega_d / math.sqrt(1.0 - zeta * zeta)
        wide_lo = max(omega_n * min(1.0 - 3.0 * zeta, 1.0 / step), omega_grid[0])
        wide_hi = min(omega_n * max(1.0 + 3.0 * zeta, step), omega_grid[n_grid - 1])
        if not (zeta < seed_ratio and wide_lo < wide_hi):
            continue
        seeds[count, 0] = min(max(omega_d, wide_lo), wide_hi)
        seeds[count, 1] = max(omega_n * (1.0 - 3.0 * zeta), omega_grid[0])
        seeds[count, 2] = min(omega_n * (1.0 + 3.0 * zeta), omega_grid[n_grid - 1])
        seeds[count, 3] = wide_lo
        seeds[count, 4] = wide_hi
        count += 1
    return count


@numba.njit(cache=CACHE, error_model="numpy")
def _slopes_at_points(m, k, c, points, slopes, first, stop):
    """d|H|^2/dw of the three responses at ``points[first:stop]`` into ``slopes`` (3, points): one jet each."""
    for p in range(first, stop):
        jets = _chain_jets(m, k, c, points[p])
        for which in range(3):
            slopes[which, p] = _squared_magnitude_jets(jets, points[p], which)[1]


@numba.njit(cache=CACHE, error_model="numpy")
def _seed_bracket(m, k, c, seed, needed, scan_points, brackets):
    """:func:`doe.response.metrics._seed_brackets` of one seed row, for the responses ``needed`` (3,) only:
    ``brackets`` (3 responses, 3) gets (holds, lo, hi) per response, 0 in ``holds`` where not needed.

    The slopes are evaluated as they are needed, the same values in the same order of tests: the ends of
    the narrow bracket, then those of the wide one where the narrow one does not bracket a maximum, then
    the scan across it where neither does; the three responses share one jet evaluation per point.
    """
    start, wide_lo, wide_hi = seed[0], seed[3], seed[4]
    n_points = 2 + scan_points
    points = np.empty(n_points)
    points[0], points[1] = seed[1], seed[2]
    ratio = wide_hi / wide_lo
    for i in range(scan_points):
        points[2 + i] = wide_lo * ratio ** (i / (scan_points - 1))
    points[2], points[n_points - 1] = wide_lo, wide_hi
    slopes = np.empty((3, n_points))
    _slopes_at_points(m, k, c, points, slopes, 0, 2)
    pending = False
    for which in range(3):
        holds = needed[which] and slopes[which, 0] > 0 and slopes[which, 1] < 0
        brackets[which, 0] = 1.0 if holds else 0.0
        brackets[which, 1], brackets[which, 2] = seed[1], seed[2]
        pending |= needed[which] and not holds
    if not pending:
        return
    _slopes_at_points(m, k, c, points, slopes, 2, 3)
    _slopes_at_points(m, k, c, points, slopes, n_points - 1, n_points)
    pending = False
    for which in range(3):
        if needed[which] and brackets[which, 0] == 0.0:
            if slopes[which, 2] > 0 and slopes[which, n_points - 1] < 0:
                brackets[which, 0], brackets[which, 1], brackets[which, 2] = 1.0, wide_lo, wide_hi
            else:
                pending = True
    if not pending:
        return
    _slopes_at_points(m, k, c, points, slopes, 3, n_points - 1)
    for which in range(3):
        if not needed[which] or brackets[which, 0] == 1.0:
            continue
        slope = slopes[which]
        nearest, turn = _INF, -1
        for i in range(scan_points - 1):
            if slope[2 + i] > 0 and slope[3 + i] < 0:
                distance = abs(math.log(math.sqrt(points[2 + i] * points[3 + i]) / start))
                if distance < nearest:
                    nearest, turn = distance, i
        if turn >= 0:
            brackets[which, 0], brackets[which, 1], brackets[which, 2] = 1.0, points[2 + turn], points[3 + turn]


@numba.njit(cache=CACHE, error_model="numpy")
def _highest(sq):
    """The highest grid sample of one response."""
    highest = sq[0]
    for i in range(1, sq.shape[0]):
        if sq[i] > highest:
            highest = sq[i]
    return highest


@numba.njit(cache=CACHE, error_model="numpy")
def _unsampled(design, start, sq, omega_grid, highest, keep_fraction):
    """:func:`doe.response.metrics._unsampled` of one seed: no interior grid candidate within a step.

    The distance is taken between the keys ``design * 1e3 + log w`` of the numpy function (same rounding).
    """
    n_grid = omega_grid.shape[0]
    step = math.log(omega_grid[1] / omega_grid[0])
    wanted = design * 1e3 + math.log(start)
    for i in range(1, n_grid - 1):
        if sq[i] > sq[i - 1] and not sq[i + 1] > sq[i] and sq[i] >= keep_fraction * highest:
            if abs(design * 1e3 + math.log(omega_grid[i]) - wanted) <= step * (1.0 + 1e-9):
                return False
    return True


@numba.njit(cache=CACHE, error_model="numpy")
def _design_peak(m, k, c, which, design, sq, omega_grid, seeds, n_seeds, brackets, keep_fraction, rel_tol,
                 max_iter):
    """:func:`doe.response.metrics._refine_peaks` of one design and response: (|H|^2, w, at_edge) of its peak.

    Candidates compete in the numpy function's order (edge peaks, refined grid candidates, maxima hidden
    beside an edge, seeds); the first of equal highest values wins.
    """
    n_grid = omega_grid.shape[0]
    last = n_grid - 1
    grid_ratio = omega_grid[1] / omega_grid[0]
    highest = _highest(sq)
    threshold = keep_fraction * highest
    best_s, best_x, best_edge = -_INF, np.nan, False
    edge_s, edge_x = -_INF, np.nan
    found_edge = False
    refined_s, refined_x = -_INF, np.nan
    found_refined = False
    hidden = np.empty((2, 3))
    n_hidden = 0
    for i in range(n_grid):
        if i == 0:
            local = sq[0] >= threshold and not sq[1] > sq[0]
        elif i == last:
            local = sq[last] >= threshold and sq[last] > sq[last - 1]
        else:
            local = sq[i] > sq[i - 1] and not sq[i + 1] > sq[i] and sq[i] >= threshold
        if not local:
            continue
        x = omega_grid[i]
        lo = omega_grid[max(i - 1, 0)]
        hi = omega_grid[min(i + 1, last)]
        if i == 0 or i == last:
            step_in = 1 if i == 0 else -1
            s_edge, g_edge, _ = _slope(m, k, c, x, which)
            if step_in * g_edge <= 0:
                # An edge peak, at its grid value; look for a maximum hidden in the last grid step.
                if not found_edge or sq[i] > edge_s:
                    edge_s, edge_x, found_edge = sq[i], x, True
                x_next = omega_grid[i + step_in]
                s_next, g_next, _ = _slope(m, k, c, x_next, which)
                found, start, lo_h, hi_h = _hidden_edge_maximum(omega_grid[i + 2 * step_in], x_next, s_next, g_next,
                                                                x, s_edge, g_edge)
                if found:
                    hidden[n_hidden, 0], hidden[n_hidden, 1], hidden[n_hidden, 2] = start, lo_h, hi_h
                    n_hidden += 1
                continue
        else:
            s_lo, s_mid, s_hi = sq[i - 1], sq[i], sq[i + 1]
            curvature = s_lo - 2.0 * s_mid + s_hi
            offset = 0.5 * (s_lo - s_hi) / curvature if curvature < 0 else 0.0
            x = x * grid_ratio ** min(max(offset, -0.5), 0.5)
        peak_x, peak_s = _newton(m, k, c, which, x, lo, hi, omega_grid[i], sq[i], rel_tol, max_iter)
        if not found_refined or peak_s > refined_s:
            refined_s, refined_x, found_refined = peak_s, peak_x, True
    for h in range(n_hidden):
        start = hidden[h, 0]
        peak_x, peak_s = _newton(m, k, c, which, start, hidden[h, 1], hidden[h, 2], start, -_INF, rel_tol, max_iter)
        if not found_refined or peak_s > refined_s:
            refined_s, refined_x, found_refined = peak_s, peak_x, True
    for s in range(n_seeds):
        if brackets[s, which, 0] == 0.0:  # no maximum in its bracket, or sampled by the grid (_peaks_of_designs)
            continue
        lo, hi = brackets[s, which, 1], brackets[s, which, 2]
        start = min(max(seeds[s, 0], lo), hi)
        peak_x, peak_s = _newton(m, k, c, which, start, lo, hi, start, -_INF, rel_tol, max_iter)
        if not found_refined or peak_s > refined_s:
            refined_s, refined_x, found_refined = peak_s, peak_x, True
    if found_edge and (not found_refined or not refined_s > edge_s):
        return edge_s, edge_x, True
    return refined_s, refined_x, False


@numba.njit(nogil=True, cache=CACHE, error_model="numpy")
def _peaks_of_designs(m, k, c, natural_freq_hz, damping_ratio, omega_grid, sq_grid, first, stop, seed_ratio,
                      scan_points, keep_fraction, rel_tol, max_iter, peak_sq, peak_omega, at_edge):
    n_modes = natural_freq_hz.shape[1]
    seeds = np.empty((n_modes, 5))
    brackets = np.empty((n_modes, 3, 3))
    needed = np.empty(3, dtype=np.bool_)
    for d in range(first, stop):
        n_seeds = _design_seeds(natural_freq_hz[d], damping_ratio[d], omega_grid, seed_ratio, seeds)
        for s in range(n_seeds):
            # A seed runs for the responses whose grid shows no maximum within a step of its mode.
            for which in range(3):
                row = sq_grid[which, d]
                needed[which] = _unsampled(d, seeds[s, 0], row, omega_grid, _highest(row), keep_fraction)
            _seed_bracket(m[d], k[d], c[d], seeds[s], needed, scan_points, brackets[s])
        for which in range(3):
            peak_sq[which, d], peak_omega[which, d], at_edge[which, d] = _design_peak(
                m[d], k[d], c[d], which, d, sq_grid[which, d], omega_grid, seeds, n_seeds, brackets, keep_fraction,
                rel_tol, max_iter)


#: Designs per thread task of the parallel search (as :data:`doe.response._numba_kernels.DESIGN_BLOCK`).
_BLOCK = 64


@numba.njit(parallel=True, nogil=True, cache=CACHE, error_model="numpy")
def _peaks_parallel(m, k, c, natural_freq_hz, damping_ratio, omega_grid, sq_grid, seed_ratio, scan_points,
                    keep_fraction, rel_tol, max_iter, peak_sq, peak_omega, at_edge):
    n = m.shape[0]
    for block in numba.prange((n + _BLOCK - 1) // _BLOCK):
        _peaks_of_designs(m, k, c, natural_freq_hz, damping_ratio, omega_grid, sq_grid, block * _BLOCK,
                          min(n, (block + 1) * _BLOCK), seed_ratio, scan_points, keep_fraction, rel_tol, max_iter,
                          peak_sq, peak_omega, at_edge)


@numba.njit(nogil=True, cache=CACHE, error_model="numpy")
def _peaks_serial(m, k, c, natural_freq_hz, damping_ratio, omega_grid, sq_grid, seed_ratio, scan_points,
                  keep_fraction, rel_tol, max_iter, peak_sq, peak_omega, at_edge):
    _peaks_of_designs(m, k, c, natural_freq_hz, damping_ratio, omega_grid, sq_grid, 0, m.shape[0], seed_ratio,
                      scan_points, keep_fraction, rel_tol, max_iter, peak_sq, peak_omega, at_edge)


def chain_peaks(m, k, c, natural_freq_hz, damping_ratio, omega_grid, sq_grid, seed_ratio, scan_points,
                keep_fraction, rel_tol, max_iter, parallel=True):
    """Peak ``|H|^2``, its ``w`` (rad/s) and the edge flag of STHT, AM and DPMI, each (3, n), of chains ``m, k, c``
    (n, N) with modes ``natural_freq_hz, damping_ratio`` (n, N) and grid scan ``sq_grid`` (3, n, n_grid) on
    ``omega_grid``; the constants are those of :mod:`doe.response.metrics`."""
    n = m.shape[0]
    peak_sq, peak_omega = np.empty((3, n)), np.empty((3, n))
    at_edge = np.empty((3, n), dtype=np.bool_)
    kernel = _peaks_parallel if parallel else _peaks_serial
    kernel(m, k, c, natural_freq_hz, damping_ratio, omega_grid, sq_grid, float(seed_ratio), int(scan_points),
           float(keep_fraction), float(rel_tol), int(max_iter), peak_sq, peak_omega, at_edge)
    return peak_sq, peak_omega, at_edge
