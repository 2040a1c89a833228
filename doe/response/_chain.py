"""The chain recursion of eq. (1) under seat excitation, and its two backends.

Eq. (1) is a chain: mass ``i`` is tied to mass ``i + 1`` by spring ``k[i]`` and
damper ``c[i]``; the last pair (K4, C4) ties the last mass to the seat. Its
matrix ``-w^2 M + j w C + K`` is tridiagonal, so the steady-state response to a
seat motion ``X_s e^{j w t}`` is a continued fraction, solved from the head
down (Thomas elimination of the tridiagonal system, one division per mass):

``mu_0 = m_0``
    apparent mass (force / acceleration) of the head alone;
``r_i = z_i / (z_i - w^2 mu_i)``, ``z_i = k_i + j w c_i``
    motion of mass ``i`` over motion of the point below spring ``i``;
``mu_{i+1} = m_{i+1} + r_i mu_i``
    apparent mass of masses ``0..i+1`` seen at mass ``i + 1``.

Then STHT = prod r_i (eq. 14a, head over seat acceleration), AM = r_{N-1}
mu_{N-1} (eq. 14c, the seat force over the seat acceleration, ``+sum m`` at
w = 0), and DPMI = j w AM (eq. 14b). Each step works with ratios of the size
of the springs and masses, never with products over the chain (as a
determinant or the polynomial of ``|H|^2`` would), so nothing overflows with
the chain length, and at w = 0 the AM is the sum of the masses exactly.

The recursion is written once, with element-wise arithmetic only, in
:mod:`doe.response._recursion` (re-exported here): given numpy arrays it runs
vectorised in the numpy backend below; :mod:`doe.response._numba_kernels`
compiles the same source for scalars and lays the fast kernels out from it.
Nothing here validates its input (see :func:`doe.response.frf.check_chain`).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ._recursion import chain_jets, chain_response, seat_stage, seat_stages, squared_magnitude_jets

BACKENDS = ("auto", "numpy", "numba")
#: Elements per temporary of the numpy backend (designs x frequencies per block): small
#: enough to stay in cache, large enough that numpy's per-call overhead does not show.
_NUMPY_BLOCK_ELEMENTS = 1 << 16


def _columns(arr):
    """(n, N) -> N arrays (n, 1): element ``i`` of every chain, broadcasting over frequencies."""
    return arr.T[:, :, None]


def _design_blocks(n_designs: int, n_freq: int):
    step = max(1, _NUMPY_BLOCK_ELEMENTS // max(1, n_freq))
    for start in range(0, n_designs, step):
        yield slice(start, min(n_designs, start + step))


@lru_cache(maxsize=1)
def _numba():
    """The compiled kernels, or None when numba does not import (tried once per process)."""
    try:
        from . import _numba_kernels
    except ImportError:
        return None
    return _numba_kernels


@lru_cache(maxsize=1)
def _numba_peaks():
    """The compiled peak search of :mod:`doe.response.metrics` (only once :func:`_numba` imports)."""
    from . import _numba_peaks
    return _numba_peaks


def numba_available() -> bool:
    return _numba() is not None


#: Address space (bytes) the compiled kernels need to start: numba's LLVM compiling the kernels peaks at
#: 0.84 GB of virtual memory in one process (measured, VmPeak; 0.37 GB for the numpy backend), and aborts
#: the process ("LLVM ERROR: out of memory") when a limit (``ulimit -v``) leaves less. Twice that as margin.
NUMBA_ADDRESS_SPACE_BYTES = 2 * 1024 ** 3
#: Memory available (bytes) below which the kernels are not compiled (resident peak 0.29 GB, measured).
NUMBA_MEMORY_BYTES = 512 * 1024 ** 2


def numba_room() -> str | None:
    """None if the compiled kernels have room to start, else why not (an address-space limit, low memory)."""
    from ..limits import available_memory_bytes, format_bytes
    try:
        import resource

        limit = resource.getrlimit(resource.RLIMIT_AS)[0]
    except (ImportError, ValueError, OSError):
        limit = -1
    if limit not in (-1, getattr(resource, "RLIM_INFINITY", -1)) and limit < NUMBA_ADDRESS_SPACE_BYTES:
        return f"the address space is limited to {format_bytes(limit)} (compiling needs about " \
               f"{format_bytes(NUMBA_ADDRESS_SPACE_BYTES)})"
    available = available_memory_bytes()
    if available is not None and available < NUMBA_MEMORY_BYTES:
        return f"only {format_bytes(available)} of memory is available"
    return None


def resolve_backend(backend: str) -> str:
    """``"auto"`` -> ``"numba"`` when numba imports and has room to compile (:func:`numba_room`), else
    ``"numpy"`` (the same numbers, slower); refuses unknown names, and ``"numba"`` without numba or room."""
    from ..errors import DoeInputError
    if backend not in BACKENDS:
        raise DoeInputError(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}")
    if backend == "auto":
        return "numba" if numba_room() is None and numba_available() else "numpy"
    if backend == "numba" and not numba_available():
        raise DoeInputError("backend 'numba' requested but numba does not import; use backend='numpy'")
    if backend == "numba" and numba_room() is not None:
        raise DoeInputError(f"backend 'numba': the compiled kernels cannot start here ({numba_room()}); use "
                            "backend 'numpy'")
    return backend


def fill_responses(m, k, c, omega, stht, am, dpmi, backend: str) -> None:
    """Write STHT, AM, DPMI at ``omega`` (rad/s, shape (1 or n, n_freq)) into (n, n_freq) arrays."""
    if backend == "numba":
        _numba().fill_responses(m, k, c, omega, stht, am, dpmi)
        return
    for block in _design_blocks(m.shape[0], omega.shape[1]):
        w = omega if omega.shape[0] == 1 else omega[block]
        stht_re, stht_im, am_re, am_im = chain_response(
            _columns(m[block]), _columns(k[block]), _columns(c[block]), w)
        stht.real[block], stht.imag[block] = stht_re, stht_im
        am.real[block], am.imag[block] = am_re, am_im
        dpmi.real[block], dpmi.imag[block] = -w * am_im, w * am_re


def fill_mass_transmissibility(m, k, c, omega, out) -> None:
    """Write the motion of every mass over the seat motion into ``out`` (n, N, n_freq), complex.

    Mass ``j`` moves ``prod_{i >= j} r_i`` times the seat: the ratios of the
    continued fraction from that mass down to the seat (module docstring), so
    ``out[:, 0]`` is the STHT and ``out[:, N - 1] = r_{N-1}``. Numpy only: it
    runs on request, off the fast path of :func:`fill_responses`.
    """
    n_masses = m.shape[1]
    for block in _design_blocks(m.shape[0], omega.shape[1]):
        w = omega if omega.shape[0] == 1 else omega[block]
        omega_sq = w * w
        mb, kb, cb = _columns(m[block]), _columns(k[block]), _columns(c[block])
        mu = mb[0] + 0j * w
        ratios = []
        for i in range(n_masses):
            z = kb[i] + 1j * w * cb[i]
            r = z / (z - omega_sq * mu)
            ratios.append(r)
            if i + 1 < n_masses:
                mu = mb[i + 1] + r * mu
        product = np.ones_like(ratios[0])
        for j in range(n_masses - 1, -1, -1):
            product = product * ratios[j]
            out[block, j] = product


def fill_squared_magnitudes(m, k, c, omega, out, backend: str, parallel: bool = True) -> None:
    """Write ``|STHT|^2, |AM|^2, |DPMI|^2`` on a common grid ``omega`` (n_freq,) into ``out`` (3, n, n_freq).

    ``parallel=False``: one thread, for callers that run blocks in threads of their own.
    """
    if backend == "numba":
        _numba().fill_squared_magnitudes(m, k, c, omega, out, parallel)
        return
    for block in _design_blocks(m.shape[0], omega.shape[0]):
        stht_re, stht_im, am_re, am_im = chain_response(
            _columns(m[block]), _columns(k[block]), _columns(c[block]), omega[None, :])
        out[0, block] = stht_re * stht_re + stht_im * stht_im
        out[1, block] = am_re * am_re + am_im * am_im
        out[2, block] = out[1, block] * omega * omega


def compliance(stiffness, damping, omega):
    """``1 / (k + j w c)`` as (re, im); 0 where the stage is rigid (``k = inf``). Numpy arrays."""
    rigid = ~np.isfinite(stiffness)
    k = np.where(rigid, 0.0, stiffness)
    z_im = omega * damping
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(rigid, 0.0, 1.0 / (k * k + z_im * z_im))
    return k * inv, -z_im * inv


def fill_seat_terms(m, k, c, seat, omega, weights, peak_omega, weighted_sq, peak_sq, backend: str) -> None:
    """Per design: ``sum_f weights[f] |T(f)|^2`` into ``weighted_sq`` (n,) and ``|T|^2`` on ``peak_omega`` into
    ``peak_sq`` (n, n_peak); ``T`` the seat-surface over floor transmissibility of body ``(m, k, c)`` on
    seat ``seat`` (n, 6): seat mass, cushion k, c, frame mass, suspension k, c (SI; k = inf: rigid).
    """
    if backend == "numba":
        _numba().fill_seat_terms(m, k, c, seat, omega, weights, peak_omega, weighted_sq, peak_sq)
        return
    for block in _design_blocks(m.shape[0], omega.shape[0] + peak_omega.shape[0]):
        mb, kb, cb = _columns(m[block]), _columns(k[block]), _columns(c[block])
        s = seat[block].T[:, :, None]
        for w, target in ((omega[None, :], None), (peak_omega[None, :], peak_sq)):
            _, _, am_re, am_im = chain_response(mb, kb, cb, w)
            surface_re, surface_im = seat_stages(am_re, am_im, w, s[0], *compliance(s[1], s[2], w), s[3],
                                                 *compliance(s[4], s[5], w))[:2]
            squared = surface_re * surface_re + surface_im * surface_im
            if target is None:
                weighted_sq[block] = squared @ weights
            else:
                target[block] = squared


def squared_magnitude_slopes(m, k, c, design, omega, responses, backend: str, parallel: bool = True):
    """``|H|^2`` and its two ``omega`` derivatives, array (len(responses), 3, n_points): design ``design[j]``
    (a row of ``m, k, c``) at ``omega[j]`` rad/s, for each response code of ``responses`` (0 STHT, 1 AM,
    2 DPMI, :func:`squared_magnitude_jets`); the codes share one jet evaluation per point."""
    design = np.asarray(design, dtype=np.int64)
    responses = np.asarray(responses, dtype=np.int64)
    if backend == "numba":
        return _numba().squared_magnitude_slopes(m, k, c, design, omega, responses, parallel)
    out = np.empty((responses.size, 3, omega.shape[0]))
    for block in _design_blocks(omega.shape[0], 1):
        rows, w = design[block], omega[block]
        jets = chain_jets(m[rows].T, k[rows].T, c[rows].T, w)
        for r, which in enumerate(responses):
            out[r, 0, block], out[r, 1, block], out[r, 2, block] = squared_magnitude_jets(jets, w, which)
    return out
