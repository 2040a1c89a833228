"""Compiled kernels for :mod:`doe.response._chain` (optional: imported only when numba is installed).

A leaf: this module imports only :mod:`doe.response._recursion` (the element-wise recursion)
and :mod:`doe.response._kernel_cache`, nothing above them.

The FRF kernels (:func:`fill_responses`, :func:`fill_squared_magnitudes`) lay the batch out
for SIMD: for one design, every stage of the recursion runs as one loop across all the
frequencies, on a structure of arrays (real and imaginary parts of ``mu`` and of the running
STHT product, one array each, in L1 cache), so that the compiler vectorises the loop (AVX2:
four frequencies per instruction) and the stage parameters ``k_i``, ``c_i``, ``m_{i+1}`` are
loaded once per stage, not once per point. The arithmetic is that of
:func:`doe.response._recursion.chain_response`, operation for operation (real arithmetic, one
reciprocal per stage, no complex division), and ``fastmath`` stays off (no reassociation, no
fused multiply-add), so the results equal the numpy backend's to the last bit in practice and
to 1e-12 relative as the tests require. Threads (``numba.prange``) take blocks of
:data:`DESIGN_BLOCK` designs each, with one scratch buffer per block.

The other kernels compile the element-wise functions of :mod:`doe.response._recursion` as they
are and loop over designs and frequencies. The one routine of its own is the eigenvalue solver behind
:func:`doe.response.modes.modal_analysis`: LAPACK's ``geev`` spends most of its time on
per-call overhead for 8 x 8 matrices, so the same state matrix is reduced to
Hessenberg form (Householder) and its eigenvalues found by the Francis
double-shift QR iteration of EISPACK's ``hqr`` (public domain), per design.

Compiled code is cached on disk, but numba checks only the timestamp of the
file that defines a kernel, not of the ``_recursion.py`` functions compiled
into it nor the flags they are compiled with. So the cache is used only while
``_recursion.py`` has the checksum recorded here (after editing that file,
update :data:`RECURSION_SOURCE_SHA256`; ``tests/test_frf.py`` checks it; until
then kernels are compiled afresh in each process: slower, never stale), and
:mod:`doe.response._kernel_cache` deletes every cached kernel compiled from
other kernel files.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from . import _recursion
from ._kernel_cache import cache_allowed

#: sha256 of doe/response/_recursion.py that the cached kernels were compiled from.
RECURSION_SOURCE_SHA256 = "808f775add0306d49e6c1324814d8f3b6f9b3c4670759a83aec7fe1f724c923b"
CACHE = cache_allowed(_recursion.__file__, RECURSION_SOURCE_SHA256)

_chain_response = numba.njit(cache=CACHE, error_model="numpy")(_recursion.chain_response)
_chain_jets = numba.njit(cache=CACHE, error_model="numpy")(_recursion.chain_jets)
_squared_magnitude_jets = numba.njit(cache=CACHE, error_model="numpy")(_recursion.squared_magnitude_jets)

#: Designs per thread task of the FRF kernels: enough work to amortise a task and its scratch
#: buffer, few enough that two threads stay balanced on the last blocks.
DESIGN_BLOCK = 64


@numba.njit(cache=CACHE, error_model="numpy")
def _sweep_stages(m, k, c, w, mu_re, mu_im, p_re, p_im):
    """The recursion of one design at every frequency ``w`` (rad/s), stage by stage (module docstring).

    Leaves the STHT in ``p_re``, ``p_im`` and the AM in ``mu_re``, ``mu_im`` (arrays like ``w``);
    the arithmetic of :func:`doe.response._recursion.chain_response`, in the same order.
    """
    n_freq = w.shape[0]
    n_masses = m.shape[0]
    m0 = m[0]
    for f in range(n_freq):
        mu_re[f] = m0
        mu_im[f] = 0.0
        p_re[f] = 1.0
        p_im[f] = 0.0
    for i in range(n_masses):
        z_re = k[i]
        damping = c[i]
        # mu of the next stage is m[i + 1] + AM; after the last stage mu holds the AM itself (+ 0.0)
        m_next = m[i + 1] if i + 1 < n_masses else 0.0
        for f in range(n_freq):
            wf = w[f]
            omega_sq = wf * wf
            z_im = wf * damping
            a_re = mu_re[f]
            a_im = mu_im[f]
            d_re = z_re - omega_sq * a_re
            d_im = z_im - omega_sq * a_im
            inv = 1.0 / (d_re * d_re + d_im * d_im)
            r_re = (z_re * d_re + z_im * d_im) * inv
            r_im = (z_im * d_re - z_re * d_im) * inv
            s_re = p_re[f]
            s_im = p_im[f]
            p_re[f] = s_re * r_re - s_im * r_im
            p_im[f] = s_re * r_im + s_im * r_re
            am_re = r_re * a_re - r_im * a_im
            am_im = r_re * a_im + r_im * a_re
            mu_re[f] = am_re + m_next
            mu_im[f] = am_im


@numba.njit(parallel=True, nogil=True, cache=CACHE, error_model="numpy")
def fill_responses(m, k, c, omega, stht, am, dpmi):
    """STHT, AM, DPMI at ``omega`` (1 or n, n_freq) rad/s into (n, n_freq) complex arrays."""
    n = m.shape[0]
    n_freq = omega.shape[1]
    per_design = omega.shape[0] > 1
    for block in numba.prange((n + DESIGN_BLOCK - 1) // DESIGN_BLOCK):
        scratch = np.empty((4, n_freq))
        for d in range(block * DESIGN_BLOCK, min(n, (block + 1) * DESIGN_BLOCK)):
            w = omega[d] if per_design else omega[0]
            _sweep_stages(m[d], k[d], c[d], w, scratch[0], scratch[1], scratch[2], scratch[3])
            for f in range(n_freq):
                am_re = scratch[0, f]
                am_im = scratch[1, f]
                stht[d, f] = complex(scratch[2, f], scratch[3, f])
                am[d, f] = complex(am_re, am_im)
                dpmi[d, f] = complex(-w[f] * am_im, w[f] * am_re)


@numba.njit(nogil=True, cache=CACHE, error_model="numpy")
def _squared_magnitudes_block(m, k, c, omega, out, first, stop, scratch):
    for d in range(first, stop):
        _sweep_stages(m[d], k[d], c[d], omega, scratch[0], scratch[1], scratch[2], scratch[3])
        for f in range(omega.shape[0]):
            s_re = scratch[2, f]
            s_im = scratch[3, f]
            a_re = scratch[0, f]
            a_im = scratch[1, f]
            out[0, d, f] = s_re * s_re + s_im * s_im
            am_sq = a_re * a_re + a_im * a_im
            out[1, d, f] = am_sq
            out[2, d, f] = am_sq * omega[f] * omega[f]


# Kernels called from threads of their own (doe.response.metrics) come as two loops over designs,
# parallel and serial, separate functions rather than one compiled twice, because numba's cache
# key does not tell a parallel compilation from a serial one.

@numba.njit(parallel=True, nogil=True, cache=CACHE, error_model="numpy")
def _squared_magnitudes_parallel(m, k, c, omega, out):
    n = m.shape[0]
    for block in numba.prange((n + DESIGN_BLOCK - 1) // DESIGN_BLOCK):
        scratch = np.empty((4, omega.shape[0]))
        _squared_magnitudes_block(m, k, c, omega, out, block * DESIGN_BLOCK, min(n, (block + 1) * DESIGN_BLOCK),
                                  scratch)


@numba.njit(nogil=True, cache=CACHE, error_model="numpy")
def _squared_magnitudes_serial(m, k, c, omega, out):
    _squared_magnitudes_block(m, k, c, omega, out, 0, m.shape[0], np.empty((4, omega.shape[0])))


def fill_squared_magnitudes(m, k, c, omega, out, parallel=True):
    """``|STHT|^2, |AM|^2, |DPMI|^2`` on the grid ``omega`` (n_freq,) into ``out`` (3, n, n_freq)."""
    (_squared_magnitudes_parallel if parallel else _squared_magnitudes_serial)(m, k, c, omega, out)


_seat_stage = numba.njit(cache=CACHE, error_model="numpy")(_recursion.seat_stage)


@numba.njit(cache=CACHE, error_model="numpy")
def _compliance(stiffness, damping, w):
    if math.isinf(stiffness):
        return 0.0, 0.0
    z_im = w * damping
    inv = 1.0 / (stiffness * stiffness + z_im * z_im)
    return stiffness * inv, -z_im * inv


@numba.njit(cache=CACHE, error_model="numpy")
def _surface_sq(m, k, c, seat, d, w):
    """|T_c T_p|^2 of design ``d`` at ``w``: _recursion.seat_stages, composed here from the compiled stage
    (numba cannot call the uncompiled one), and the cushion alone when there is no suspension."""
    _, _, am_re, am_im = _chain_response(m[d], k[d], c[d], w)
    mu_re, omega_sq = seat[d, 0] + am_re, w * w
    tc_re, tc_im = _seat_stage(mu_re, am_im, *_compliance(seat[d, 1], seat[d, 2], w), omega_sq)
    if math.isinf(seat[d, 4]):
        return tc_re * tc_re + tc_im * tc_im
    frame_re, frame_im = seat[d, 3] + tc_re * mu_re - tc_im * am_im, tc_re * am_im + tc_im * mu_re
    tp_re, tp_im = _seat_stage(frame_re, frame_im, *_compliance(seat[d, 4], seat[d, 5], w), omega_sq)
    return (tc_re * tc_re + tc_im * tc_im) * (tp_re * tp_re + tp_im * tp_im)


@numba.njit(parallel=True, nogil=True, cache=CACHE, error_model="numpy")
def fill_seat_terms(m, k, c, seat, omega, weights, peak_omega, weighted_sq, peak_sq):
    """Weighted sum of |T|^2 over ``omega`` and |T|^2 on ``peak_omega``, per design (see doe.response._chain.fill_seat_terms)."""
    for d in numba.prange(m.shape[0]):
        total = 0.0
        for f in range(omega.shape[0]):
            total += weights[f] * _surface_sq(m, k, c, seat, d, omega[f])
        weighted_sq[d] = total
        for f in range(peak_omega.shape[0]):
            peak_sq[d, f] = _surface_sq(m, k, c, seat, d, peak_omega[f])


@numba.njit(cache=CACHE, error_model="numpy")
def _slopes_at(m, k, c, design, omega, responses, out, j):
    """``|H|^2`` and its two omega derivatives of each response code in ``responses`` (0 STHT, 1 AM,
    2 DPMI) for point ``j``: design ``design[j]`` at ``omega[j]``; one jet evaluation serves them all."""
    d = design[j]
    w = omega[j]
    jets = _chain_jets(m[d], k[d], c[d], w)
    for r in range(responses.shape[0]):
        out[r, 0, j], out[r, 1, j], out[r, 2, j] = _squared_magnitude_jets(jets, w, responses[r])


@numba.njit(parallel=True, nogil=True, cache=CACHE, error_model="numpy")
def _slopes_parallel(m, k, c, design, omega, responses, out):
    for j in numba.prange(omega.shape[0]):
        _slopes_at(m, k, c, design, omega, responses, out, j)


@numba.njit(nogil=True, cache=CACHE, error_model="numpy")
def _slopes_serial(m, k, c, design, omega, responses, out):
    for j in range(omega.shape[0]):
        _slopes_at(m, k, c, design, omega, responses, out, j)


#: Points below which one thread does the work: the Newton iteration ends on a
#: few designs, and a parallel launch waits for every worker, which on a busy
#: machine costs a scheduler time slice per call.
_PARALLEL_MIN_DESIGNS = 4096


def squared_magnitude_slopes(m, k, c, design, omega, responses, parallel=True):
    """``|H|^2`` and its two derivatives in omega, (len(responses), 3, n_points), of design ``design[j]``
    (rows of ``m, k, c``, not copied) at ``omega[j]`` rad/s, for each response code in ``responses``."""
    out = np.empty((responses.shape[0], 3, omega.shape[0]))
    kernel = _slopes_parallel if parallel and omega.shape[0] >= _PARALLEL_MIN_DESIGNS else _slopes_serial
    kernel(m, k, c, design, omega, responses, out)
    return out


@numba.njit(cache=CACHE)
def _hessenberg(a):
    """Reduce ``a`` (S, S) in place to upper Hessenberg form by Householder reflections (a similarity)."""
    S = a.shape[0]
    v = np.empty(S)
    for col in range(S - 2):
        alpha = 0.0
        for i in range(col + 1, S):
            alpha += a[i, col] * a[i, col]
        if alpha == 0.0:
            continue
        alpha = math.sqrt(alpha)
        if a[col + 1, col] > 0:
            alpha = -alpha
        v[col + 1] = a[col + 1, col] - alpha
        vnorm2 = v[col + 1] * v[col + 1]
        for i in range(col + 2, S):
            v[i] = a[i, col]
            vnorm2 += v[i] * v[i]
        beta = 2.0 / vnorm2
        for j in range(col, S):
            s = 0.0
            for i in range(col + 1, S):
                s += v[i] * a[i, j]
            s *= beta
            for i in range(col + 1, S):
                a[i, j] -= s * v[i]
        for i in range(S):
            s = 0.0
            for j in range(col + 1, S):
                s += a[i, j] * v[j]
            s *= beta
            for j in range(col + 1, S):
                a[i, j] -= s * v[j]
        a[col + 1, col] = alpha
        for i in range(col + 2, S):
            a[i, col] = 0.0


@numba.njit(cache=CACHE)
def _hqr(h, wr, wi):
    """Eigenvalues of the upper Hessenberg ``h`` (destroyed) into ``wr``, ``wi``: EISPACK ``hqr``.

    Real eigenvalues get ``wi == 0`` exactly; a complex pair gets ``-z, +z``.
    Deflation at a negligible subdiagonal element; exceptional shifts after
    10 and 20 iterations; NaN for the eigenvalues not found in 60 iterations.
    The one-letter names are those of EISPACK's ``hqr``, to read the two side by side.
    """
    S = h.shape[0]
    anorm = 0.0
    for i in range(S):
        for j in range(max(i - 1, 0), S):
            anorm += abs(h[i, j])
    nn = S - 1
    t = 0.0
    its = 0
    x = y = z = w = p = q = r = s = 0.0
    while nn >= 0:
        l = nn
        while l >= 1:
            s = abs(h[l - 1, l - 1]) + abs(h[l, l])
            if s == 0.0:
                s = anorm
            if abs(h[l, l - 1]) + s == s:
                h[l, l - 1] = 0.0
                break
            l -= 1
        x = h[nn, nn]
        if l == nn:
            wr[nn] = x + t
            wi[nn] = 0.0
            nn -= 1
            its = 0
            continue
        y = h[nn - 1, nn - 1]
        w = h[nn, nn - 1] * h[nn - 1, nn]
        if l == nn - 1:
            p = 0.5 * (y - x)
            q = p * p + w
            z = math.sqrt(abs(q))
            x += t
            if q >= 0.0:
                z = p + math.copysign(z, p)
                wr[nn - 1] = x + z
                wr[nn] = x - w / z if z != 0.0 else x + z
                wi[nn - 1] = 0.0
                wi[nn] = 0.0
            else:
                wr[nn - 1] = x + p
                wr[nn] = x + p
                wi[nn - 1] = -z
                wi[nn] = z
            nn -= 2
            its = 0
            continue
        if its == 60:
            for i in range(nn + 1):
                wr[i] = np.nan
                wi[i] = np.nan
            return
        if its == 10 or its == 20:
            t += x
            for i in range(nn + 1):
                h[i, i] -= x
            s = abs(h[nn, nn - 1]) + abs(h[nn - 1, nn - 2])
            x = 0.75 * s
            y = x
            w = -0.4375 * s * s
        its += 1
        m = nn - 2
        while m >= l:
            z = h[m, m]
            r = x - z
            s = y - z
            p = (r * s - w) / h[m + 1, m] + h[m, m + 1]
            q = h[m + 1, m + 1] - z - r - s
            r = h[m + 2, m + 1]
            s = abs(p) + abs(q) + abs(r)
            p /= s
            q /= s
            r /= s
            if m == l:
                break
            u = abs(h[m, m - 1]) * (abs(q) + abs(r))
            v = abs(p) * (abs(h[m - 1, m - 1]) + abs(z) + abs(h[m + 1, m + 1]))
            if u + v == v:
                break
            m -= 1
        for i in range(m + 2, nn + 1):
            h[i, i - 2] = 0.0
            if i != m + 2:
                h[i, i - 3] = 0.0
        for k in range(m, nn):
            if k != m:
                p = h[k, k - 1]
                q = h[k + 1, k - 1]
                r = 0.0
                if k != nn - 1:
                    r = h[k + 2, k - 1]
                x = abs(p) + abs(q) + abs(r)
                if x != 0.0:
                    p /= x
                    q /= x
                    r /= x
            s = math.copysign(math.sqrt(p * p + q * q + r * r), p)
            if s != 0.0:
                if k == m:
                    if l != m:
                        h[k, k - 1] = -h[k, k - 1]
                else:
                    h[k, k - 1] = -s * x
                p += s
                x = p / s
                y = q / s
                z = r / s
                q /= p
                r /= p
                for j in range(k, nn + 1):
                    p = h[k, j] + q * h[k + 1, j]
                    if k != nn - 1:
                        p += r * h[k + 2, j]
                        h[k + 2, j] -= p * z
                    h[k + 1, j] -= p * y
                    h[k, j] -= p * x
                mmin = nn if nn < k + 3 else k + 3
                for i in range(l, mmin + 1):
                    p = x * h[i, k] + y * h[i, k + 1]
                    if k != nn - 1:
                        p += z * h[i, k + 2]
                        h[i, k + 2] -= p * r
                    h[i, k + 1] -= p * q
                    h[i, k] -= p


@numba.njit(cache=CACHE)
def _eigenvalues_at(a, real, imag, d):
    h = a[d].copy()
    _hessenberg(h)
    _hqr(h, real[d], imag[d])


@numba.njit(parallel=True, nogil=True, cache=CACHE)
def _eigenvalues_parallel(a, real, imag):
    for d in numba.prange(a.shape[0]):
        _eigenvalues_at(a, real, imag, d)


@numba.njit(nogil=True, cache=CACHE)
def _eigenvalues_serial(a, real, imag):
    for d in range(a.shape[0]):
        _eigenvalues_at(a, real, imag, d)


def state_eigenvalues(a, parallel=True):
    """Eigenvalues (real parts, imaginary parts), each (n, S), of the state matrices ``a`` (n, S, S)."""
    real, imag = np.empty(a.shape[:2]), np.empty(a.shape[:2])
    (_eigenvalues_parallel if parallel else _eigenvalues_serial)(a, real, imag)
    return real, imag


@numba.njit(cache=CACHE)
def _chain_modes_at(m, k, c, d, a, wr, wi, frequency, ratio):
    """Modes of chain ``d``: :func:`doe.response.modes.state_matrix` (balanced) built in ``a`` (2N, 2N) with the
    same arithmetic, its eigenvalues, then :func:`doe.response.modes._modes_of_state` (stable order by frequency)."""
    n_masses = m.shape[1]
    k_max, m_min = k[d, 0], m[d, 0]
    for i in range(1, n_masses):
        k_max = max(k_max, k[d, i])
        m_min = min(m_min, m[d, i])
    scale = math.sqrt(k_max / m_min)
    factor = 1.0 / scale
    a[:, :] = 0.0
    for i in range(n_masses):
        v = n_masses + i
        a[i, v] = scale
        k_diagonal = k[d, i] + k[d, i - 1] if i > 0 else k[d, i]
        c_diagonal = c[d, i] + c[d, i - 1] if i > 0 else c[d, i]
        a[v, i] = -k_diagonal / m[d, i] * factor
        a[v, v] = -c_diagonal / m[d, i] * 1.0
        if i + 1 < n_masses:
            a[v + 1, i] = k[d, i] / m[d, i + 1] * factor
            a[v, i + 1] = k[d, i] / m[d, i] * factor
            a[v + 1, v] = c[d, i] / m[d, i + 1] * 1.0
            a[v, v + 1] = c[d, i] / m[d, i] * 1.0
    _hessenberg(a)
    _hqr(a, wr, wi)
    size = wr.shape[0]
    freq = np.empty(size)
    for j in range(size):
        freq[j] = wi[j] / (2.0 * np.pi) if wi[j] > 0 else np.inf
    order = np.empty(size, dtype=np.int64)
    for j in range(size):  # stable insertion sort by frequency (numpy's argsort, kind="stable")
        at = j
        while at > 0 and freq[order[at - 1]] > freq[j]:
            order[at] = order[at - 1]
            at -= 1
        order[at] = j
    for i in range(n_masses):
        j = order[i]
        if wi[j] > 0 and math.isfinite(freq[j]):
            frequency[d, i] = freq[j]
            ratio[d, i] = -wr[j] / math.hypot(wr[j], wi[j])
        else:
            frequency[d, i] = np.nan
            ratio[d, i] = np.nan


@numba.njit(parallel=True, nogil=True, cache=CACHE)
def _chain_modes_parallel(m, k, c, frequency, ratio):
    n = m.shape[0]
    size = 2 * m.shape[1]
    for block in numba.prange((n + DESIGN_BLOCK - 1) // DESIGN_BLOCK):
        a, wr, wi = np.empty((size, size)), np.empty(size), np.empty(size)
        for d in range(block * DESIGN_BLOCK, min(n, (block + 1) * DESIGN_BLOCK)):
            _chain_modes_at(m, k, c, d, a, wr, wi, frequency, ratio)


@numba.njit(nogil=True, cache=CACHE)
def _chain_modes_serial(m, k, c, frequency, ratio):
    size = 2 * m.shape[1]
    a, wr, wi = np.empty((size, size)), np.empty(size), np.empty(size)
    for d in range(m.shape[0]):
        _chain_modes_at(m, k, c, d, a, wr, wi, frequency, ratio)


def chain_modes(m, k, c, parallel=True):
    """Damped natural frequencies (Hz) and damping ratios, each (n, N), of chains ``m, k, c`` (n, N): the
    balanced state matrix, its eigenvalues and their order, per design in one pass (no (n, 2N, 2N) temporaries)."""
    frequency, ratio = np.empty(m.shape), np.empty(m.shape)
    (_chain_modes_parallel if parallel else _chain_modes_serial)(m, k, c, frequency, ratio)
    return frequency, ratio
