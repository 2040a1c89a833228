"""Exact summary metrics of the responses of eq. (14a-c): peaks, their frequencies, the whole-body mode.

Each peak is located on a coarse log-spaced grid and then refined on the
analytic response: ``|H|^2`` is a smooth (rational) function of ``w``, whose
first two derivatives come from the same continued fraction as ``H``
(:func:`doe.response._chain.chain_jets`). A safeguarded Newton iteration on
``d|H|^2/dw = 0`` inside the grid bracket of each candidate converges to the
stationary point to rounding, so a coarse grid and a dense one agree to far
below 1e-6 Hz. A maximum at an edge of the band (the slope points out of the
band there) is reported at the edge and flagged, never moved inside silently.

Candidates are every local maximum of the grid (edges included) whose
``|H|^2`` is at least a tenth of the highest, plus a maximum hidden next to an
edge peak (found from the values and slopes at the edge and its neighbour),
plus one per mode (below).

Why no peak is missed. Near a mode of damping ratio ``zeta`` the response is
close to a resonance curve ``P / (1 + (dw / (zeta w))^2)``; on a log grid of
step ``r`` the sample nearest its top holds at least ``1 / (1 + (r / (2
zeta))^2)`` of it, a tenth (the candidate threshold) only while ``r <= 6
zeta``. A grid therefore misses light modes (64 points over 0.5-20 Hz resolve
zeta >= 0.01, 3 points miss an AM peak by 52 %), and two modes within one
grid step, or a resonance on the steep rise of the DPMI, defeat it for
heavier ones too. So every mode lighter than :data:`SEED_DAMPING_RATIO`
(0.3) whose peak can lie in the band gets a Newton candidate of its own,
started at its damped natural frequency inside ``w_n (1 +- 3 zeta)`` widened
to a grid step either way; what is left to the grid are the broad maxima of
heavily damped modes, and for those a log step of at most
:data:`MAX_GRID_LOG_STEP` (0.16, a ratio of 1.17 between points) is needed:
:func:`minimum_grid_points`, 25 over 0.5-20 Hz. That minimum is measured
(``benchmarks/bench_peak_grid.py``, seeds 7 and 8): on 240 000 random chains
spanning the factor bounds of :mod:`doe.limits` (every mass, spring and
damper of a paper subject scaled by 0.1-10 independently, both unit presets,
bands 0.5-20, 1-80 and 0.1-5 Hz), every peak on the minimum grid agreed with
a 20 000-point grid to 1e-11, but in 4 chains of the 1-80 Hz band, where a
maximum beside an antiresonance at the band edge differed by at most 0.14 %.
Fewer points than the minimum are refused (:func:`check_grid_points`).

The whole-body mode. ``f1_hz`` and ``zeta1`` are the oscillatory mode that
dominates the AM resonance: the mode whose pole ``lambda`` lies nearest to
``j w_AM`` (``w_AM = 2 pi resonance_hz``), which makes its term
``R / (j w - lambda)`` of the modal expansion of the AM the largest there
(``tests/test_hardening_metrics.py`` checks this against the residues on a
population). Where it switches. ``f1_hz`` and ``zeta1`` name a mode, so
they jump where the mode so chosen changes: exactly at the designs whose two
nearest poles are equally distant from j 2 pi resonance_hz, while
``resonance_hz`` itself moves continuously. Near the paper's subjects (every
element scaled by 0.5-1.5) the nearest pole is at least four times nearer
than the next in 20 000 random bodies, so no switch occurs there; over the
factor bounds of :mod:`doe.limits` (0.1-10) the resonance can lie between two
modes, neither of which dominates it, and a switch happens there: e.g. from
a nearly critically damped mode (0.051 Hz, zeta 0.9998) to a 3.91 Hz mode
(zeta 0.345) when K4 of one body grows by 1e-15 of itself, at an unchanged
1.30 Hz resonance (``tests/test_metrics.py``). The lowest oscillatory mode would be
no better: in about 7 % of a population it is such a nearly critically
damped mode that hardly shows in any response. Where no mode oscillates,
``f1_hz`` and ``zeta1`` are empty and ``f1_overdamped`` is True.

An undamped mode (damping ratio below 1e-9, zero to rounding) inside the band
has no finite peak: such a chain is refused, with the same message from
either backend.
"""

from __future__ import annotations

import os
import queue
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
import pandas as pd

from . import _chain
from ..model.body import BodyModel
from ..model.lumped import LumpedModel
from ..errors import DoeInputError
from ..limits import GRID_POINTS_MAX, format_bytes
from ._hermite import edge_step_slope
from .frf import check_band, check_chain
from .modes import modal_analysis

METRIC_COLUMNS = ("peak_stht", "peak_stht_hz", "peak_am_kg", "resonance_hz", "peak_dpmi_N_s_m",
                  "peak_dpmi_hz", "static_mass_kg", "f1_hz", "zeta1")
EDGE_FLAG_COLUMNS = ("peak_stht_at_edge", "peak_am_at_edge", "peak_dpmi_at_edge")
#: Every boolean column of the metrics: the edge flags, then True where no mode oscillates (f1_hz empty).
FLAG_COLUMNS = EDGE_FLAG_COLUMNS + ("f1_overdamped",)
#: Metric -> the flag under which its value is censored (an edge value, or no oscillating mode).
CENSOR_FLAGS = {"peak_stht": "peak_stht_at_edge", "peak_stht_hz": "peak_stht_at_edge",
                "peak_am_kg": "peak_am_at_edge", "resonance_hz": "peak_am_at_edge",
                "peak_dpmi_N_s_m": "peak_dpmi_at_edge", "peak_dpmi_hz": "peak_dpmi_at_edge",
                "f1_hz": "f1_overdamped", "zeta1": "f1_overdamped"}
#: (peak value column, its frequency column, edge flag column) per response, in _chain order.
_PEAKS = (("peak_stht", "peak_stht_hz", "peak_stht_at_edge"),
          ("peak_am_kg", "resonance_hz", "peak_am_at_edge"),
          ("peak_dpmi_N_s_m", "peak_dpmi_hz", "peak_dpmi_at_edge"))
DEFAULT_CHUNK_SIZE = 32768
#: Relative Newton step in w below which the iteration stops; the step is still
#: taken, so with quadratic convergence the peak is placed to about 1e-14.
_REL_TOL = 1e-8
_MAX_ITER = 80
#: Grid local maxima refined besides the highest: those with |H|^2 at least this
#: fraction of it. A resonance sampled half a grid step (3 % for 64 points over
#: 0.5-20 Hz) off its top keeps this fraction of its height down to zeta ~ 0.01.
_KEEP_FRACTION = 0.1


#: Modes inside the band lighter than this get a Newton candidate of their own (module docstring).
SEED_DAMPING_RATIO = 0.3
#: Largest step of the log grid, ln(f[i+1] / f[i]): 24 steps over 0.5-20 Hz (module docstring).
MAX_GRID_LOG_STEP = 0.16
#: Grid points by default: 64 (more than the minimum over 0.5-20 Hz; wider bands get their minimum).
DEFAULT_GRID_POINTS = 64
#: Modal damping ratio below which a mode counts as undamped (zero to the eigenvalue solver's rounding).
UNDAMPED_RATIO = 1e-9
#: Grid samples (3 responses x designs x points) held per block: 64 MB of scratch per worker thread.
_MAX_SCAN_ELEMENTS = 1 << 23


def minimum_grid_points(fmin_hz: float, fmax_hz: float) -> int:
    """Fewest grid points over the band: log steps of at most :data:`MAX_GRID_LOG_STEP` (25 over 0.5-20 Hz)."""
    return int(np.ceil(1.0 + np.log(fmax_hz / fmin_hz) / MAX_GRID_LOG_STEP))


def check_grid_points(grid_points, fmin_hz: float, fmax_hz: float, option: str = "grid_points") -> int:
    """``grid_points`` between :func:`minimum_grid_points` and :data:`doe.limits.GRID_POINTS_MAX`.

    ``None`` is the default grid: :data:`DEFAULT_GRID_POINTS`, or the minimum for a wider band.
    """
    least = minimum_grid_points(fmin_hz, fmax_hz)
    if grid_points is None:
        return max(DEFAULT_GRID_POINTS, least)
    named = f"{option} {grid_points!r}" if option.startswith("-") else f"{option} = {grid_points!r}"
    if isinstance(grid_points, bool) or not float(grid_points).is_integer() or grid_points < least:
        raise DoeInputError(f"{named}: the peak search over {fmin_hz:g}-{fmax_hz:g} Hz needs a "
                            f"grid of at least {least} points (fewer miss peaks; see doe.response.metrics)")
    if grid_points > GRID_POINTS_MAX:
        scan = 3 * 8 * float(grid_points)
        raise DoeInputError(f"{named} is more than {GRID_POINTS_MAX} points (far fewer already "
                            f"give every peak exactly); it would need {format_bytes(scan)} of scan memory per design "
                            "and thread")
    return int(grid_points)


def _grid_candidates(sq_grid, keep_fraction):
    """Grid points to refine: interior local maxima of ``|H|^2`` within ``keep_fraction`` of the highest.

    An edge is a candidate only where it is the highest grid point: an edge
    below an interior grid value cannot hold the band maximum (the refined
    interior peak is at least that value). Returns (design index, grid index)
    pairs sorted by design; each design's grid maximum is always among them.
    """
    highest = sq_grid.max(axis=1, keepdims=True)
    rising = sq_grid[:, 1:] > sq_grid[:, :-1]
    local = np.empty(sq_grid.shape, dtype=bool)
    local[:, 1:-1] = rising[:, :-1] & ~rising[:, 1:]
    local[:, 1:-1] &= sq_grid[:, 1:-1] >= keep_fraction * highest
    local[:, 0] = (sq_grid[:, 0] >= keep_fraction * highest[:, 0]) & ~rising[:, 0]
    local[:, -1] = (sq_grid[:, -1] >= keep_fraction * highest[:, 0]) & rising[:, -1]
    return np.nonzero(local)


def _hidden_edge_maxima(x_far, x_next, s_next, g_next, x_edge, s_edge, g_edge):
    """A maximum near an edge peak that the grid values, rising towards the edge, do not show.

    ``x_next`` and ``x_far`` are the first and second grid points in from the
    edge, ``s`` and ``g`` values and slopes (d/dw) of ``|H|^2``. Two cases:
    the slope at ``x_next`` points away from the edge, so a maximum lies
    between ``x_far`` and ``x_next``; or both slopes point to the edge while
    the cubic Hermite interpolant through the two ends turns down and up again
    in between (a shallow maximum and minimum within the last grid step).
    Returns ``(found, start, lo, hi)``.
    """
    # Along t = (w - w_next) / span, 0 at the neighbour and 1 at the edge:
    # dp/dt = a + b t + q t^2 for the Hermite cubic p(t).
    span, a, b, q, discriminant = edge_step_slope(x_next, s_next, g_next, x_edge, s_edge, g_edge)
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.sqrt(np.maximum(discriminant, 0.0))
        t_max, t_min = (-b - root) / (2.0 * q), (-b + root) / (2.0 * q)
    dip = (a > 0) & (q > 0) & (discriminant > 0) & (t_max > 0) & (t_min < 1)
    beyond = a < 0
    x_min = x_next + t_min * span
    start = np.where(dip, x_next + t_max * span, x_next)
    lo = np.where(dip, np.minimum(x_next, x_min), np.minimum(x_far, x_next))
    hi = np.where(dip, np.maximum(x_next, x_min), np.maximum(x_far, x_next))
    return dip | beyond, start, lo, hi


def _newton_maximise(system, x, lo, hi, best_x, best_s, which, parallel):
    """Safeguarded Newton on d|H|^2/dw = 0 per candidate, from ``x`` inside ``[lo, hi]`` (rad/s).

    The bracket shrinks with the sign of the slope; a step that leaves it, or a
    convex point, bisects. Returns the stationary point and ``|H|^2`` there,
    or the best point seen (``best_x``, ``best_s`` start with the grid sample)
    if that is higher: the result is never below a sampled value.
    """
    peak_x, peak_s = best_x.copy(), best_s.copy()
    active = np.arange(x.size)
    for _ in range(_MAX_ITER):
        if active.size == 0:
            break
        xa = x[active]
        value, slope, curvature = system.slopes(active, xa, which, parallel)
        better = value > best_s[active]
        best_s[active[better]], best_x[active[better]] = value[better], xa[better]
        lo[active] = np.where(slope > 0, xa, lo[active])
        hi[active] = np.where(slope < 0, xa, hi[active])
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(curvature < 0, -slope / curvature, np.nan)
        small = np.abs(step) <= _REL_TOL * xa
        converged = small | (slope == 0) | (hi[active] - lo[active] <= _REL_TOL * xa)
        new_x = xa + step
        outside = ~((new_x >= lo[active]) & (new_x <= hi[active]))
        new_x[outside] = 0.5 * (lo[active][outside] + hi[active][outside])
        x[active] = new_x
        done = active[converged]
        peak_x[done] = np.where(small[converged], new_x[converged], xa[converged])
        peak_s[done] = value[converged]
        active = active[~converged]
    worse = ~(peak_s >= best_s * (1.0 - 1e-14))
    peak_x[worse], peak_s[worse] = best_x[worse], best_s[worse]
    return peak_x, peak_s


def _refine_peaks(system, omega_grid, sq_grid, which, parallel, seeds, brackets):
    """Maximise ``|H|^2`` of response ``which`` per design; returns (peak |H|, w of peak, at_edge).

    ``system`` is a :class:`ChainSystem` or a :class:`doe.response.general.LumpedSystem`; ``seeds``
    are (design, start, narrow, wide) of the modes that get a candidate of their own (:func:`_mode_seeds`),
    ``brackets`` the ``(holds, lo, hi)`` of this response's :func:`_seed_brackets`.
    """
    n_grid = sq_grid.shape[1]
    design, index = _grid_candidates(sq_grid, _KEEP_FRACTION)
    holds, seed_lo, seed_hi = brackets
    keep = np.flatnonzero(holds & _unsampled(seeds[0], seeds[1], design, index, omega_grid))
    seeds = (seeds[0][keep], np.clip(seeds[1][keep], seed_lo[keep], seed_hi[keep]), seed_lo[keep], seed_hi[keep])
    x = omega_grid[index]
    grid_s = sq_grid[design, index]
    lo = omega_grid[np.maximum(index - 1, 0)]
    hi = omega_grid[np.minimum(index + 1, n_grid - 1)]
    at_edge = np.zeros(design.size, dtype=bool)
    extra = []
    # A candidate on an edge is an edge peak if the slope points out of the band
    # there (then also look for a maximum hidden in the last grid step);
    # otherwise the maximum lies between the edge and its neighbour.
    for edge, step_in in ((0, 1), (n_grid - 1, -1)):
        on_edge = np.flatnonzero(index == edge)
        if on_edge.size == 0:
            continue
        d = design[on_edge]
        s_edge, g_edge, _ = system.slopes(d, x[on_edge], which, parallel)
        outward = step_in * g_edge <= 0
        at_edge[on_edge] = outward
        d, s_edge, g_edge = d[outward], s_edge[outward], g_edge[outward]
        x_next = np.full(d.size, omega_grid[edge + step_in])
        s_next, g_next, _ = system.slopes(d, x_next, which, parallel)
        found, start, lo_h, hi_h = _hidden_edge_maxima(omega_grid[edge + 2 * step_in], x_next, s_next, g_next,
                                                       omega_grid[edge], s_edge, g_edge)
        extra.append((d[found], start[found], lo_h[found], hi_h[found]))
    # Parabola through the three grid values around an interior candidate
    # (equal steps in log w) as the start, inside the bracket by construction.
    inner = np.flatnonzero((index > 0) & (index < n_grid - 1))
    s_lo, s_mid, s_hi = (sq_grid[design[inner], index[inner] + j] for j in (-1, 0, 1))
    curvature = s_lo - 2.0 * s_mid + s_hi
    with np.errstate(divide="ignore", invalid="ignore"):
        offset = np.where(curvature < 0, 0.5 * (s_lo - s_hi) / curvature, 0.0)
    x[inner] *= (omega_grid[1] / omega_grid[0]) ** np.clip(offset, -0.5, 0.5)

    # Refine the other candidates, and any hidden maxima (no sample of theirs yet).
    refine = np.flatnonzero(~at_edge)
    pieces = [(design[refine], x[refine], lo[refine], hi[refine], omega_grid[index[refine]], grid_s[refine])]
    pieces += [(d, start, lo_h, hi_h, start, np.full(d.size, -np.inf)) for d, start, lo_h, hi_h in extra + [seeds]]
    refined_design, start, lo, hi, best_x, best_s = (np.concatenate(p) for p in zip(*pieces))
    refined_x, refined_s = _newton_maximise(system.take(refined_design), start, lo, hi, best_x, best_s, which,
                                            parallel)
    # Every candidate competes: edge peaks at their grid value, the others refined.
    edge = np.flatnonzero(at_edge)
    design = np.concatenate([design[edge], refined_design])
    peak_s = np.concatenate([grid_s[edge], refined_s])
    peak_x = np.concatenate([omega_grid[index[edge]], refined_x])
    flags = np.concatenate([np.ones(edge.size, dtype=bool), np.zeros(refined_design.size, dtype=bool)])
    order = np.lexsort((-peak_s, design))
    first = order[np.r_[True, design[order][1:] != design[order][:-1]]]
    return np.sqrt(peak_s[first]), peak_x[first], flags[first]


@dataclass(frozen=True, eq=False)
class ChainSystem:
    """What the peak search needs of a batch of chains of eq. (1): grid scans, slopes, modes.

    :class:`doe.response.general.LumpedSystem` is the same for general
    models; :func:`compute_system_metrics` takes either.
    """

    mass_kg: np.ndarray
    stiffness_N_m: np.ndarray
    damping_N_s_m: np.ndarray
    backend: str

    @property
    def n(self) -> int:
        return self.mass_kg.shape[0]

    @property
    def static_mass_kg(self) -> np.ndarray:
        return self.mass_kg.sum(axis=1)

    def take(self, index) -> "ChainSystem":
        return ChainSystem(self.mass_kg[index], self.stiffness_N_m[index], self.damping_N_s_m[index], self.backend)

    def fill_squared_magnitudes(self, omega, out, parallel: bool) -> None:
        _chain.fill_squared_magnitudes(self.mass_kg, self.stiffness_N_m, self.damping_N_s_m, omega, out,
                                       self.backend, parallel)

    def slopes(self, index, omega, which: int, parallel: bool):
        """``|H|^2`` of response ``which`` and its two ``omega`` derivatives at ``omega`` (k,) for designs ``index``."""
        out = _chain.squared_magnitude_slopes(self.mass_kg, self.stiffness_N_m, self.damping_N_s_m, index, omega,
                                              (which,), self.backend, parallel)
        return out[0, 0], out[0, 1], out[0, 2]

    def slopes_of_every_response(self, index, omega, parallel: bool):
        """:meth:`slopes` of the three responses at once, array (3 responses, 3, k): one evaluation per point."""
        return _chain.squared_magnitude_slopes(self.mass_kg, self.stiffness_N_m, self.damping_N_s_m, index, omega,
                                               (0, 1, 2), self.backend, parallel)

    def modes(self, parallel: bool):
        return modal_analysis(self.mass_kg, self.stiffness_N_m, self.damping_N_s_m, backend=self.backend,
                              threads=None if parallel else 1)


def _mode_seeds(natural_freq_hz, damping_ratio, omega_grid):
    """Candidates of the modes lighter than :data:`SEED_DAMPING_RATIO` near the band, one per mode.

    Returns (design, start, narrow, wide): ``start`` the damped natural frequency (rad/s, clipped to
    the band), ``narrow`` the bracket ``w_n (1 +- 3 zeta)`` and ``wide`` that bracket widened to at
    least one grid step either way (a zero of the response next to the pole can move the peak
    further than the mode's width), each a (lo, hi) pair clipped to the band. Modes just outside
    the band are seeded too: their peak can lie inside.
    """
    omega_d = 2.0 * np.pi * natural_freq_hz
    step = omega_grid[1] / omega_grid[0]
    with np.errstate(invalid="ignore", divide="ignore"):
        omega_n = omega_d / np.sqrt(1.0 - damping_ratio * damping_ratio)
        narrow = (np.maximum(omega_n * (1.0 - 3.0 * damping_ratio), omega_grid[0]),
                  np.minimum(omega_n * (1.0 + 3.0 * damping_ratio), omega_grid[-1]))
        wide = (np.maximum(omega_n * np.minimum(1.0 - 3.0 * damping_ratio, 1.0 / step), omega_grid[0]),
                np.minimum(omega_n * np.maximum(1.0 + 3.0 * damping_ratio, step), omega_grid[-1]))
        seeded = (damping_ratio < SEED_DAMPING_RATIO) & (wide[0] < wide[1])
    design, mode = np.nonzero(seeded)
    narrow = tuple(edge[design, mode] for edge in narrow)
    wide = tuple(edge[design, mode] for edge in wide)
    return design, np.clip(omega_d[design, mode], *wide), narrow, wide


def _unsampled(seed_design, start, design, index, omega_grid):
    """Mask of the mode seeds with no grid candidate of their design within one grid step of the mode.

    A mode the grid shows as a local maximum within a step is refined from that sample already;
    only the others need a Newton run of their own (which keeps the cost of seeding small). A
    candidate on an edge of the band does not count: it may be an edge peak, which is not refined,
    with the mode's own maximum hidden within the last grid step.
    """
    if seed_design.size == 0:
        return np.zeros(0, dtype=bool)
    interior = (index > 0) & (index < omega_grid.size - 1)
    design, index = design[interior], index[interior]
    step = np.log(omega_grid[1] / omega_grid[0])
    # One sorted key per candidate: design number, then log frequency (spans far less than 1000).
    keys = np.sort(design * 1e3 + np.log(omega_grid[index]))
    wanted = seed_design * 1e3 + np.log(start)
    at = np.searchsorted(keys, wanted)
    nearest = np.full(wanted.size, np.inf)
    for neighbour in (at - 1, at):
        inside = (neighbour >= 0) & (neighbour < keys.size)
        nearest[inside] = np.minimum(nearest[inside], np.abs(keys[neighbour[inside]] - wanted[inside]))
    return nearest > step * (1.0 + 1e-9)


#: Slopes sampled across a seed's wide bracket when its ends do not bracket a maximum (:func:`_seed_brackets`).
_SEED_SCAN_POINTS = 9


def _seed_brackets(system, seeds, parallel):
    """Per response (STHT, AM, DPMI), ``(holds, lo, hi)`` of every seed: whether its bracket holds a maximum,
    ``|H|^2`` rising at ``lo`` and falling at ``hi``: the narrow bracket where it does, else the wide one,
    else the step of a scan across the wide bracket where the slope turns from rising to falling
    nearest the mode.

    Ends that do not bracket (both rising, say) can still hold a maximum between them: a resonance
    followed by its antiresonance, with the response rising again beyond, as the DPMI (``w |AM|``)
    does towards the top of the band. So the wide bracket is scanned at :data:`_SEED_SCAN_POINTS`
    points (eight equal log steps: about 0.75 zeta each where the bracket is the mode's 6 zeta);
    only seeds whose slope never turns from rising to falling there are dropped: the maximum of
    their bracket is then one of its ends or the end of a rise, a sample no higher than what the
    other candidates find. The brackets of a mode are the same for the three responses, so one
    evaluation per point serves them all.
    """
    seed_design, start, narrow, wide = seeds
    fraction = np.linspace(0.0, 1.0, _SEED_SCAN_POINTS)
    with np.errstate(invalid="ignore", divide="ignore"):
        scan = wide[0][:, None] * (wide[1] / wide[0])[:, None] ** fraction
    scan[:, 0], scan[:, -1] = wide[0], wide[1]
    points = np.column_stack([narrow[0], narrow[1], scan])  # (seeds, 2 + scan points)
    slopes = system.slopes_of_every_response(np.repeat(seed_design, points.shape[1]), points.ravel(), parallel)
    middle = np.sqrt(scan[:, :-1] * scan[:, 1:])
    from_start = np.abs(np.log(middle / start[:, None]))
    rows = np.arange(seed_design.size)
    out = []
    for which in range(3):
        slope = slopes[which, 1].reshape(points.shape)
        lo, hi = narrow[0].copy(), narrow[1].copy()
        holds = (slope[:, 0] > 0) & (slope[:, 1] < 0)
        wide_holds = ~holds & (slope[:, 2] > 0) & (slope[:, -1] < 0)
        lo[wide_holds], hi[wide_holds] = wide[0][wide_holds], wide[1][wide_holds]
        holds |= wide_holds
        turns = (slope[:, 2:-1] > 0) & (slope[:, 3:] < 0)
        distance = np.where(turns, from_start, np.inf)
        step = np.argmin(distance, axis=1)
        turned = ~holds & np.isfinite(distance[rows, step])
        lo[turned], hi[turned] = scan[turned, step[turned]], scan[turned, step[turned] + 1]
        out.append((holds | turned, lo, hi))
    return out


def _refuse_undamped(natural_freq_hz, damping_ratio, band_hz, labels, offset):
    with np.errstate(invalid="ignore"):
        undamped = (damping_ratio < UNDAMPED_RATIO) & (natural_freq_hz >= band_hz[0]) & (natural_freq_hz <= band_hz[1])
    if undamped.any():
        d, j = np.argwhere(undamped)[0]
        name = f"chain {labels[offset + d]}" if labels is not None else f"chain {offset + d} (0-based)"
        raise DoeInputError(f"{name} is undamped: its mode at {natural_freq_hz[d, j]:.6g} Hz has damping ratio "
                            f"{damping_ratio[d, j]:.2g}, so its responses have no finite peak in the band "
                            f"{band_hz[0]:g}-{band_hz[1]:g} Hz; give every mode some damping")


def whole_body_mode(natural_freq_hz, damping_ratio, resonance_hz):
    """Per design, the column of the oscillatory mode whose pole lies nearest ``j 2 pi resonance_hz``.

    Poles ``-zeta w_n + j w_d`` with ``w_n = w_d / sqrt(1 - zeta^2)``; -1 where no mode oscillates.
    """
    omega_d = 2.0 * np.pi * np.asarray(natural_freq_hz, dtype=float)
    zeta = np.asarray(damping_ratio, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        sigma = zeta * omega_d / np.sqrt(1.0 - zeta * zeta)
        distance = np.hypot(sigma, omega_d - 2.0 * np.pi * np.asarray(resonance_hz, dtype=float)[:, None])
    distance = np.where(np.isfinite(distance), distance, np.inf)
    column = np.argmin(distance, axis=1)
    return np.where(np.isfinite(distance.min(axis=1)), column, -1)


def _peaks(system, natural_freq_hz, damping_ratio, omega_grid, sq_grid, parallel):
    """Per response (STHT, AM, DPMI), :func:`_refine_peaks`' (peak |H|, w of peak, at_edge) of every design,
    with the seeds of its modes; ``sq_grid`` (3, n, n_grid) holds the grid scan."""
    seeds = _mode_seeds(natural_freq_hz, damping_ratio, omega_grid)
    brackets = _seed_brackets(system, seeds, parallel)
    return [_refine_peaks(system, omega_grid, sq_grid[which], which, parallel, seeds, brackets[which])
            for which in range(3)]


def _compiled_peaks(system, natural_freq_hz, damping_ratio, omega_grid, sq_grid, parallel):
    """:func:`_peaks` of a :class:`ChainSystem` of the numba backend, compiled: one pass per design
    (:mod:`doe.response._numba_peaks`), free of numpy's passes over the candidates; the same numbers."""
    peak_sq, peak_omega, at_edge = _chain._numba_peaks().chain_peaks(
        system.mass_kg, system.stiffness_N_m, system.damping_N_s_m, natural_freq_hz, damping_ratio, omega_grid,
        sq_grid, SEED_DAMPING_RATIO, _SEED_SCAN_POINTS, _KEEP_FRACTION, _REL_TOL, _MAX_ITER, parallel)
    return [(np.sqrt(peak_sq[which]), peak_omega[which], at_edge[which]) for which in range(3)]


def _metrics_of_chunk(system, omega_grid, band_hz, sq_grid, parallel, labels=None, offset=0):
    """Metrics of one block of designs; ``sq_grid`` (3, n, n_grid) is scratch space for the grid scan."""
    natural_freq_hz, damping_ratio = system.modes(parallel)
    _refuse_undamped(natural_freq_hz, damping_ratio, band_hz, labels, offset)
    system.fill_squared_magnitudes(omega_grid, sq_grid, parallel)
    compiled = isinstance(system, ChainSystem) and system.backend == "numba"
    peaks = (_compiled_peaks if compiled else _peaks)(system, natural_freq_hz, damping_ratio, omega_grid, sq_grid,
                                                      parallel)
    result = {}
    for (peak, peak_hz, flag), (result[peak], omega_peak, result[flag]) in zip(_PEAKS, peaks):
        # Edge peaks at the band edges as given, not at (2 pi f) / (2 pi).
        edge_hz = np.where(omega_peak == omega_grid[0], band_hz[0], band_hz[1])
        result[peak_hz] = np.where(result[flag], edge_hz, np.clip(omega_peak / (2.0 * np.pi), *band_hz))
    result["static_mass_kg"] = system.static_mass_kg
    column = whole_body_mode(natural_freq_hz, damping_ratio, result["resonance_hz"])
    rows = np.arange(system.n)
    oscillates = column >= 0
    result["f1_hz"] = np.where(oscillates, natural_freq_hz[rows, np.maximum(column, 0)], np.nan)
    result["zeta1"] = np.where(oscillates, damping_ratio[rows, np.maximum(column, 0)], np.nan)
    result["f1_overdamped"] = ~oscillates
    return result


def compute_metrics(mass_kg, stiffness_N_m, damping_N_s_m, fmin_hz: float = 0.5, fmax_hz: float = 20.0,
                    grid_points: int | None = None, chunk_size: int = DEFAULT_CHUNK_SIZE,
                    backend: str = "auto", threads: int | None = None, labels=None) -> dict[str, np.ndarray]:
    """Peak responses and the whole-body mode of ``n`` chains of eq. (1) in the band ``[fmin_hz, fmax_hz]``.

    Parameters
    ----------
    mass_kg, stiffness_N_m, damping_N_s_m : array_like, shape (n, N)
        The chains, kg, N/m, N s/m (see :func:`doe.response.frf.check_chain`).
    fmin_hz, fmax_hz : float
        Band searched for the peaks, Hz, positive and finite, ``fmin_hz <
        fmax_hz``. The defaults 0.5-20 Hz are the range of ISO 5982:2001 and
        of the paper's figures.
    grid_points : int, optional
        Points of the coarse log-spaced grid the peaks are first located on
        (default :data:`DEFAULT_GRID_POINTS`, or the minimum for a wide band),
        from :func:`minimum_grid_points` (25 over 0.5-20 Hz) to
        :data:`doe.limits.GRID_POINTS_MAX`. The result does not depend on it
        (module docstring: lighter modes than the grid resolves are seeded).
    chunk_size : int
        Designs per block: memory is bounded by the block, whatever ``n``
        (blocks are made smaller for very fine grids).
    backend : {"auto", "numpy", "numba"}
        Evaluation of the responses (see :func:`doe.response.frf.frequency_response`).
    threads : int, optional
        Blocks solved at once in worker threads (each block single-threaded),
        default one per CPU: the numpy work between the compiled kernels then
        runs in parallel too. A single block runs in the calling thread with
        parallel kernels.
    labels : sequence of str, optional
        One name per chain, for messages (a refused undamped chain).

    Returns
    -------
    dict of ndarray (n,)
        :data:`METRIC_COLUMNS`: ``peak_stht`` (max |STHT|, eq. 14a) and
        ``peak_stht_hz``; ``peak_am_kg`` (max |AM|, eq. 14c, kg) and
        ``resonance_hz`` where it occurs; ``peak_dpmi_N_s_m`` (max |DPMI|,
        eq. 14b) and ``peak_dpmi_hz``; ``static_mass_kg`` (sum of the masses,
        the f -> 0 limit of AM); ``f1_hz`` and ``zeta1``, damped natural
        frequency and damping ratio of the mode that dominates the AM
        resonance, whose pole lies nearest j 2 pi ``resonance_hz``: they
        switch to another mode, and jump, where two poles are equally
        distant from j 2 pi resonance_hz (module docstring; NaN where no
        mode oscillates). Then
        :data:`FLAG_COLUMNS`, boolean: the edge flags, True where the band
        maximum lies on an edge of the band (the response still rises beyond
        it), in which case the value and frequency reported are those at the
        edge; and ``f1_overdamped``, True where no mode oscillates.

    Raises
    ------
    DoeInputError
        Bad chains or options, a grid too coarse or too fine
        (:func:`check_grid_points`), or a chain with an undamped mode in the band.
    """
    m, k, c = check_chain(mass_kg, stiffness_N_m, damping_N_s_m)
    return compute_system_metrics(ChainSystem(m, k, c, _chain.resolve_backend(backend)), fmin_hz, fmax_hz,
                                  grid_points, chunk_size, threads, labels)


def compute_system_metrics(system, fmin_hz: float = 0.5, fmax_hz: float = 20.0, grid_points: int | None = None,
                           chunk_size: int = DEFAULT_CHUNK_SIZE, threads: int | None = None,
                           labels=None) -> dict[str, np.ndarray]:
    """:func:`compute_metrics` of a :class:`ChainSystem` or a :class:`doe.response.general.LumpedSystem`."""
    fmin_hz, fmax_hz = check_band(fmin_hz, fmax_hz)
    threads = (os.cpu_count() or 1) if threads is None else threads
    for name, value in (("chunk_size", chunk_size), ("threads", threads)):
        if isinstance(value, bool) or int(value) != value or value < 1:
            raise DoeInputError(f"{name} = {value!r} must be an integer of at least 1")
    grid_points = check_grid_points(grid_points, fmin_hz, fmax_hz)
    if labels is not None and len(labels) != system.n:
        raise DoeInputError(f"{len(labels)} labels for {system.n} chains")
    omega_grid = 2.0 * np.pi * np.geomspace(fmin_hz, fmax_hz, grid_points)
    n = system.n
    chunk_size = max(1, min(int(chunk_size), _MAX_SCAN_ELEMENTS // (3 * grid_points)))
    out = {name: np.empty(n) for name in METRIC_COLUMNS}
    out.update({name: np.empty(n, dtype=bool) for name in FLAG_COLUMNS})
    blocks = [slice(start, min(n, start + chunk_size)) for start in range(0, n, chunk_size)]
    workers = min(int(threads), len(blocks))
    # One scan buffer per worker, reused block after block: fresh pages for each
    # block would cost more in page faults than the scan itself.
    buffers = queue.SimpleQueue()
    for _ in range(workers):
        buffers.put(np.empty((3, min(n, chunk_size), omega_grid.size)))

    def solve(block):
        buffer = buffers.get()
        size = block.stop - block.start
        sq_grid = buffer if size == buffer.shape[1] else np.empty((3, size, omega_grid.size))
        try:
            chunk = _metrics_of_chunk(system.take(block), omega_grid, (fmin_hz, fmax_hz), sq_grid,
                                      parallel=workers == 1, labels=labels, offset=block.start)
        finally:
            buffers.put(buffer)
        for name, values in chunk.items():
            out[name][block] = values

    if workers > 1:
        with ThreadPoolExecutor(workers) as pool:
            list(pool.map(solve, blocks))
    else:
        for block in blocks:
            solve(block)
    return out


def model_metrics(model, fmin_hz: float = 0.5, fmax_hz: float = 20.0, backend: str = "auto",
                  **options) -> dict[str, np.ndarray]:
    """:func:`compute_metrics` of any model: a :class:`doe.model.body.BodyModel` or a general model.

    A :class:`doe.model.lumped.LumpedModel` goes through the chain's solver
    when its topology is a chain, through :mod:`doe.response.general` otherwise.
    ``options``: ``grid_points``, ``chunk_size``, ``threads``.
    """
    if isinstance(model, LumpedModel):
        from .general import LumpedSystem, as_chain

        chain = as_chain(model)
        if chain is None:
            return compute_system_metrics(LumpedSystem(model, _chain.resolve_backend(backend)), fmin_hz, fmax_hz,
                                          **options)
        model = chain
    return compute_metrics(model.mass_kg, model.stiffness_N_m, model.damping_N_s_m, fmin_hz, fmax_hz,
                           backend=backend, **options)


def body_metrics(model: BodyModel | LumpedModel, fmin_hz: float = 0.5, fmax_hz: float = 20.0,
                 **options) -> pd.DataFrame:
    """:func:`model_metrics` of every body of ``model``: one row per body.

    Columns ``subject`` (the model's labels), :data:`METRIC_COLUMNS`, then
    :data:`FLAG_COLUMNS`. ``options`` go to :func:`compute_metrics`.
    """
    metrics = model_metrics(model, fmin_hz, fmax_hz, labels=model.labels, **options)
    frame = pd.DataFrame({"subject": list(model.labels)})
    for name in METRIC_COLUMNS + FLAG_COLUMNS:
        frame[name] = metrics[name]
    return frame
