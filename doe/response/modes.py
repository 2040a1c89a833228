"""Damped modes of the chain of eq. (1): natural frequencies and damping ratios, batched.

Eq. (1) with the seat held still is ``M x'' + C x' + K x = 0`` with the
symmetric tridiagonal M, C, K that follow from it (not the printed eq. 2b/2c,
docs/ERRATA.md). Written in state space ``y = (x, x')``,

``y' = A y``,  ``A = [[0, I], [-M^-1 K, -M^-1 C]]``  (2N x 2N),

whose eigenvalues ``lambda`` come as complex-conjugate pairs (oscillatory
modes) and real values (overdamped motion). An oscillatory pair gives the
damped natural frequency ``|Im lambda| / (2 pi)`` and the damping ratio
``-Re lambda / |lambda|``. :func:`modal_analysis_matrices` does the same for
any lumped model given its M, C and K (:mod:`doe.response.general`).
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from . import _chain
from ._frf_base import check_chain

#: Designs per eigenvalue block: bounds the (block, 2N, 2N) state matrices in memory.
_EIG_CHUNK = 16384


def _tridiagonal_bands(coupling):
    """Diagonal (n, N) and off-diagonal (n, N-1) of eq. (1)'s C or K from the dampers or springs.

    Row ``i`` holds ``k[i-1] + k[i]`` on the diagonal (``k[-1]`` read as 0:
    the head has no spring above it) and ``-k[i]`` beside it; the last spring
    (K4) ties the last mass to the seat and appears only on the diagonal.
    """
    diagonal = coupling.copy()
    diagonal[:, 1:] += coupling[:, :-1]
    return diagonal, -coupling[:, :-1]


def chain_matrices(mass_kg, stiffness_N_m, damping_N_s_m):
    """Batched mass, damping and stiffness matrices of eq. (1), each (n, N, N), symmetric.

    Arrays are taken as validated (:func:`doe.response.frf.check_chain`).
    """
    m, k, c = (np.asarray(a, dtype=float) for a in (mass_kg, stiffness_N_m, damping_N_s_m))
    n, n_masses = m.shape
    index = np.arange(n_masses)
    matrices = []
    for diagonal, off_diagonal in ((m, m[:, :0]), _tridiagonal_bands(c), _tridiagonal_bands(k)):
        matrix = np.zeros((n, n_masses, n_masses))
        matrix[:, index, index] = diagonal
        if off_diagonal.shape[1]:
            matrix[:, index[1:], index[:-1]] = matrix[:, index[:-1], index[1:]] = off_diagonal
        matrices.append(matrix)
    return tuple(matrices)


def state_matrix(mass_kg, stiffness_N_m, damping_N_s_m, velocity_scale_rad_s=None) -> np.ndarray:
    """The state-space matrix ``A`` (n, 2N, 2N) of the seat-fixed chain (module docstring).

    With ``velocity_scale_rad_s`` (n,) the state is ``(x, x' / scale)``: a
    similar matrix, same eigenvalues, whose entries are all of the order of
    the natural frequencies when the scale is (a balanced matrix, for
    accurate eigenvalues). Built from the bands directly, without the N x N
    matrices.
    """
    m, k, c = (np.asarray(a, dtype=float) for a in (mass_kg, stiffness_N_m, damping_N_s_m))
    n, n_masses = m.shape
    scale = np.ones((n, 1)) if velocity_scale_rad_s is None else np.asarray(velocity_scale_rad_s, float)[:, None]
    i = np.arange(n_masses)
    v = n_masses + i
    a = np.zeros((n, 2 * n_masses, 2 * n_masses))
    a[:, i, v] = scale
    for columns, (diagonal, off_diagonal), factor in ((i, _tridiagonal_bands(k), 1.0 / scale),
                                                      (v, _tridiagonal_bands(c), 1.0)):
        a[:, v, columns] = -diagonal / m * factor
        a[:, v[1:], columns[:-1]] = -off_diagonal / m[:, 1:] * factor
        a[:, v[:-1], columns[1:]] = -off_diagonal / m[:, :-1] * factor
    return a


def _modes_of_block(m, k, c, backend, parallel):
    if backend == "numba":  # the same steps compiled per design, without the (n, 2N, 2N) matrices
        return _chain._numba().chain_modes(m, k, c, parallel)
    # Balance the state: velocities over sqrt(max k / min m), of the order of the natural frequencies.
    a = state_matrix(m, k, c, velocity_scale_rad_s=np.sqrt(k.max(axis=1) / m.min(axis=1)))
    return _modes_of_state(a, m.shape[1], backend, parallel)


def _modes_of_state(a, n_masses, backend, parallel):
    """Damped natural frequencies and damping ratios (n, n_masses) from state matrices ``a`` (n, 2N, 2N)."""
    if backend == "numba":
        real, imag = _chain._numba().state_eigenvalues(a, parallel)
        eigenvalues = real + 1j * imag
    else:
        eigenvalues = np.linalg.eigvals(a).astype(complex)
    # One eigenvalue per oscillatory pair (Im > 0); real eigenvalues (Im exactly
    # 0 from the real Schur form of the QR iteration) carry no frequency.
    oscillatory = eigenvalues.imag > 0
    frequency = np.where(oscillatory, eigenvalues.imag / (2.0 * np.pi), np.inf)
    # |lambda| by hypot, as the compiled chain_modes does (numpy's complex abs can differ from it by an ulp)
    ratio = np.where(oscillatory, -eigenvalues.real / np.hypot(eigenvalues.real, eigenvalues.imag), np.nan)
    order = np.argsort(frequency, axis=1, kind="stable")[:, :n_masses]
    frequency = np.take_along_axis(frequency, order, axis=1)
    ratio = np.take_along_axis(ratio, order, axis=1)
    frequency[~np.isfinite(frequency)] = np.nan
    ratio[np.isnan(frequency)] = np.nan
    return frequency, ratio


def matrix_state(mass_kg, damping_matrix, stiffness_matrix) -> np.ndarray:
    """The balanced state matrix (n, 2N, 2N) of any lumped model: masses (n, N), C and K (n, N, N).

    ``[[0, s I], [-M^-1 K / s, -M^-1 C]]`` with ``s = sqrt(max K_ii / min m)``
    per model (the velocity scale of :func:`state_matrix`), M diagonal.
    """
    m = np.asarray(mass_kg, dtype=float)
    n, n_masses = m.shape
    scale = np.sqrt(np.einsum("nii->ni", stiffness_matrix).max(axis=1) / m.min(axis=1))[:, None, None]
    i = np.arange(n_masses)
    a = np.zeros((n, 2 * n_masses, 2 * n_masses))
    a[:, i, n_masses + i] = scale[:, :, 0]
    a[:, n_masses:, :n_masses] = -stiffness_matrix / m[:, :, None] / scale
    a[:, n_masses:, n_masses:] = -damping_matrix / m[:, :, None]
    return a


def modal_analysis_matrices(mass_kg, damping_matrix, stiffness_matrix, backend: str = "auto",
                            threads: int | None = None):
    """:func:`modal_analysis` of models given by their matrices: masses (n, N), C and K (n, N, N), SI.

    For any topology (:mod:`doe.response.general` builds C and K of a
    :class:`doe.model.lumped.LumpedModel`); same returns and backends as
    :func:`modal_analysis`, whose chains give the same numbers through this path.
    """
    m = np.asarray(mass_kg, dtype=float)
    backend = _chain.resolve_backend(backend)
    threads = (os.cpu_count() or 1) if threads is None else int(threads)
    frequency, ratio = np.empty(m.shape), np.empty(m.shape)
    for start in range(0, m.shape[0], _EIG_CHUNK):
        block = slice(start, start + _EIG_CHUNK)
        a = matrix_state(m[block], damping_matrix[block], stiffness_matrix[block])
        frequency[block], ratio[block] = _modes_of_state(a, m.shape[1], backend, threads > 1)
    return frequency, ratio


def modal_analysis(mass_kg, stiffness_N_m, damping_N_s_m, backend: str = "auto", threads: int | None = None):
    """Damped natural frequencies and damping ratios of ``n`` chains of eq. (1), seat fixed.

    Parameters
    ----------
    mass_kg, stiffness_N_m, damping_N_s_m : array_like, shape (n, N)
        The chains, kg, N/m, N s/m (see :func:`doe.response.frf.check_chain`).
    backend : {"auto", "numpy", "numba"}
        ``"numpy"``: LAPACK ``geev`` through :func:`numpy.linalg.eigvals`;
        ``"numba"`` (the ``"auto"`` choice when numba imports): the same
        eigenproblem by compiled Householder reduction and Francis double-shift
        QR, free of LAPACK's per-call overhead on these small matrices. The two
        agree to about 1e-12 relative.
    threads : int, optional
        Threads to use, default one per CPU: over blocks of designs for the
        numpy backend (LAPACK runs without the interpreter lock), inside the
        kernel for numba; 1 for a caller that runs its own threads.

    Returns
    -------
    natural_freq_hz : ndarray, shape (n, N)
        Damped natural frequencies ``|Im lambda| / (2 pi)``, Hz, ascending.
    damping_ratio : ndarray, shape (n, N)
        ``zeta = -Re lambda / |lambda|`` of the same modes (dimensionless).

    Notes
    -----
    The 2N eigenvalues of the state matrix form oscillatory conjugate pairs,
    each reported once, and real eigenvalues (overdamped, non-oscillatory
    motion), which have no damped natural frequency. A chain with only
    ``n_osc < N`` oscillatory pairs reports them in the first ``n_osc``
    columns and ``NaN`` in both arrays in the remaining ``N - n_osc``. With
    the paper's Table 13 dampers every subject has two or three oscillatory
    modes and two to four real eigenvalues, so column 0 is the lowest
    oscillatory mode (the whole-body mode), NaN only if no mode oscillates.
    """
    m, k, c = check_chain(mass_kg, stiffness_N_m, damping_N_s_m)
    backend = _chain.resolve_backend(backend)
    blocks = [slice(start, start + _EIG_CHUNK) for start in range(0, m.shape[0], _EIG_CHUNK)]
    frequency = np.empty(m.shape)
    ratio = np.empty(m.shape)

    def solve(block):
        frequency[block], ratio[block] = _modes_of_block(m[block], k[block], c[block], backend, threads > 1)

    threads = (os.cpu_count() or 1) if threads is None else int(threads)
    if backend == "numpy" and threads > 1 and len(blocks) > 1:
        with ThreadPoolExecutor(threads) as pool:
            list(pool.map(solve, blocks))
    else:
        for block in blocks:
            solve(block)
    return frequency, ratio
