"""Modal analysis (doe.response.modes) against the undamped eigenproblem, perturbation theory and closed forms."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from doe.response._chain import numba_available
from doe.model.body import body_models
from doe.errors import DoeInputError
from doe.response.modes import chain_matrices, modal_analysis, state_matrix

from test_frf import eq1_matrices

BACKENDS = ["numpy", pytest.param("numba", marks=pytest.mark.skipif(not numba_available(), reason="no numba"))]


@pytest.fixture(scope="module")
def paper():
    return body_models()


def undamped_modes(m, k):
    """Natural frequencies (Hz) and mass-normalised mode shapes of K phi = w^2 M phi (eq. 1, C = 0)."""
    mass, _, stiffness = eq1_matrices(m, k, np.zeros_like(k))
    w_sq, shapes = scipy.linalg.eigh(stiffness, mass)
    return np.sqrt(w_sq) / (2 * np.pi), shapes


def test_chain_matrices_are_those_of_eq1(paper):
    mass, damping, stiffness = chain_matrices(paper.mass_kg, paper.stiffness_N_m, paper.damping_N_s_m)
    for i in range(paper.n_bodies):
        expected = eq1_matrices(paper.mass_kg[i], paper.stiffness_N_m[i], paper.damping_N_s_m[i])
        for got, want in zip((mass[i], damping[i], stiffness[i]), expected):
            np.testing.assert_array_equal(got, want)
            np.testing.assert_array_equal(got, got.T)  # symmetric, unlike the printed eq. 2b/2c


def test_state_matrix_is_that_of_eq1(paper):
    # A = [[0, I], [-M^-1 K, -M^-1 C]] from the written-out matrices; scaled velocities are a similarity.
    a = state_matrix(paper.mass_kg, paper.stiffness_N_m, paper.damping_N_s_m)
    scale = np.arange(1.0, 10.0)
    scaled = state_matrix(paper.mass_kg, paper.stiffness_N_m, paper.damping_N_s_m, velocity_scale_rad_s=scale)
    for i in range(paper.n_bodies):
        mass, damping, stiffness = eq1_matrices(paper.mass_kg[i], paper.stiffness_N_m[i], paper.damping_N_s_m[i])
        expected = np.block([[np.zeros((4, 4)), np.eye(4)],
                             [-np.linalg.solve(mass, stiffness), -np.linalg.solve(mass, damping)]])
        np.testing.assert_allclose(a[i], expected, rtol=1e-15, atol=0)
        t = np.diag(np.r_[np.ones(4), np.full(4, 1 / scale[i])])
        np.testing.assert_allclose(scaled[i], t @ expected @ np.linalg.inv(t), rtol=1e-14, atol=1e-12)


@pytest.mark.parametrize("backend", BACKENDS)
def test_undamped_limit_matches_generalised_eigenproblem(paper, backend):
    frequency, ratio = modal_analysis(paper.mass_kg, paper.stiffness_N_m, np.zeros_like(paper.damping_N_s_m),
                                      backend=backend)
    for i in range(paper.n_bodies):
        expected, _ = undamped_modes(paper.mass_kg[i], paper.stiffness_N_m[i])
        np.testing.assert_allclose(frequency[i], expected, rtol=1e-10)
    np.testing.assert_allclose(ratio, 0.0, atol=1e-10)


@pytest.mark.parametrize("backend", BACKENDS)
def test_light_damping_matches_first_order_perturbation(paper, backend):
    # For light damping, lambda_r = -phi_r^T C phi_r / 2 + j w_r (mass-normalised phi):
    # zeta_r = phi_r^T C phi_r / (2 w_r), frequency shift of second order.
    scale = 1e-4
    frequency, ratio = modal_analysis(paper.mass_kg, paper.stiffness_N_m, scale * paper.damping_N_s_m,
                                      backend=backend)
    for i in range(paper.n_bodies):
        expected_hz, shapes = undamped_modes(paper.mass_kg[i], paper.stiffness_N_m[i])
        _, damping, _ = eq1_matrices(paper.mass_kg[i], paper.stiffness_N_m[i], scale * paper.damping_N_s_m[i])
        zeta = np.einsum("ir,ij,jr->r", shapes, damping, shapes) / (2 * 2 * np.pi * expected_hz)
        np.testing.assert_allclose(frequency[i], expected_hz, rtol=1e-6)
        np.testing.assert_allclose(ratio[i], zeta, rtol=1e-3)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("zeta", [0.0, 0.05, 0.4, 0.99])
def test_one_mass_closed_form(zeta, backend):
    m, k = 8.0, 2.0e4
    c = 2 * zeta * np.sqrt(k * m)
    frequency, ratio = modal_analysis([[m]], [[k]], [[c]], backend=backend)
    np.testing.assert_allclose(frequency[0, 0], np.sqrt(k / m) * np.sqrt(1 - zeta**2) / (2 * np.pi), rtol=1e-10)
    np.testing.assert_allclose(ratio[0, 0], zeta, rtol=1e-10, atol=1e-14)


@pytest.mark.parametrize("backend", BACKENDS)
def test_overdamped_modes_are_nan(backend):
    # zeta = 1.5: two real eigenvalues, no oscillation.
    m, k = 8.0, 2.0e4
    frequency, ratio = modal_analysis([[m]], [[k]], [[3.0 * np.sqrt(k * m)]], backend=backend)
    assert np.isnan(frequency[0, 0]) and np.isnan(ratio[0, 0])


def test_paper_subjects_sorted_with_nan_last(paper):
    frequency, ratio = modal_analysis(paper.mass_kg, paper.stiffness_N_m, paper.damping_N_s_m)
    assert frequency.shape == ratio.shape == (9, 4)
    assert np.isfinite(frequency[:, 0]).all()
    for row, zeta in zip(frequency, ratio):
        finite = np.isfinite(row)
        assert np.all(np.diff(row[finite]) > 0)
        assert not finite[np.argmin(finite):].any()  # NaN only after every finite one
        assert np.array_equal(np.isfinite(zeta), finite)
        assert np.all((zeta[finite] > 0) & (zeta[finite] < 1))


def test_eigenvalues_are_roots_of_the_dynamic_stiffness(paper):
    # lambda = -zeta w_n + j w_d makes det(lambda^2 M + lambda C + K) vanish.
    frequency, ratio = modal_analysis(paper.mass_kg, paper.stiffness_N_m, paper.damping_N_s_m)
    for i in range(paper.n_bodies):
        mass, damping, stiffness = eq1_matrices(paper.mass_kg[i], paper.stiffness_N_m[i], paper.damping_N_s_m[i])
        for f_d, zeta in zip(frequency[i], ratio[i]):
            if np.isnan(f_d):
                continue
            w_n = 2 * np.pi * f_d / np.sqrt(1 - zeta**2)
            lam = -zeta * w_n + 1j * 2 * np.pi * f_d
            singular = np.linalg.svd(lam**2 * mass + lam * damping + stiffness, compute_uv=False)
            assert singular[-1] < 1e-10 * singular[0]


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 6).flatmap(lambda n: st.tuples(
    st.lists(st.floats(0.5, 60.0), min_size=n, max_size=n),
    st.lists(st.floats(1e3, 5e5), min_size=n, max_size=n))))
def test_property_undamped_chain_of_any_length(chain):
    m, k = (np.asarray(a) for a in chain)
    expected, _ = undamped_modes(m, k)
    for backend in ("numpy", "numba") if numba_available() else ("numpy",):
        frequency, _ = modal_analysis(m[None], k[None], np.zeros((1, len(m))), backend=backend)
        np.testing.assert_allclose(frequency[0], expected, rtol=1e-8)


@pytest.mark.skipif(not numba_available(), reason="numba not installed")
@settings(max_examples=40, deadline=None)
@given(st.integers(1, 6).flatmap(lambda n: st.tuples(
    st.lists(st.floats(0.5, 60.0), min_size=n, max_size=n),
    st.lists(st.floats(1e3, 5e5), min_size=n, max_size=n),
    st.lists(st.floats(1.0, 5e3), min_size=n, max_size=n))))
def test_property_compiled_qr_agrees_with_lapack(chain):
    m, k, c = (np.asarray(a)[None] for a in chain)
    a = modal_analysis(m, k, c, backend="numpy")
    b = modal_analysis(m, k, c, backend="numba")
    for x, y in zip(a, b):
        np.testing.assert_array_equal(np.isnan(x), np.isnan(y))
        np.testing.assert_allclose(y, x, rtol=1e-9)


@pytest.mark.skipif(not numba_available(), reason="numba not installed")
def test_compiled_qr_agrees_with_lapack_on_many_designs(paper):
    rng = np.random.default_rng(7)
    pick = rng.integers(0, 9, 20000)
    f = rng.lognormal(0.0, 0.3, (3, 20000, 4))
    m, k, c = paper.mass_kg[pick] * f[0], paper.stiffness_N_m[pick] * f[1], paper.damping_N_s_m[pick] * f[2]
    a = modal_analysis(m, k, c, backend="numpy")
    b = modal_analysis(m, k, c, backend="numba")
    for x, y in zip(a, b):
        np.testing.assert_array_equal(np.isnan(x), np.isnan(y))
        finite = np.isfinite(x)
        assert np.max(np.abs(y[finite] - x[finite]) / np.abs(x[finite])) < 1e-11


@pytest.mark.skipif(not numba_available(), reason="numba not installed")
@pytest.mark.parametrize("parallel", [True, False])
def test_compiled_chain_modes_equal_the_state_matrix_path(paper, parallel):
    # _numba_kernels.chain_modes builds the balanced state matrix of modes.state_matrix per design and orders
    # the eigenvalues as modes._modes_of_state does: the same numbers as those two steps with the compiled QR.
    from doe.response import _numba_kernels
    from doe.response.modes import _modes_of_state

    rng = np.random.default_rng(24)
    pick = rng.integers(0, 9, 5000)
    f = np.exp(rng.uniform(np.log(0.1), np.log(10.0), (3, 5000, 4)))  # the factor bounds of doe.limits
    m, k, c = paper.mass_kg[pick] * f[0], paper.stiffness_N_m[pick] * f[1], paper.damping_N_s_m[pick] * f[2]
    a = state_matrix(m, k, c, velocity_scale_rad_s=np.sqrt(k.max(axis=1) / m.min(axis=1)))
    reference = _modes_of_state(a, 4, "numba", parallel)
    compiled = _numba_kernels.chain_modes(m, k, c, parallel)
    assert np.isnan(reference[0]).any() and np.isfinite(reference[0]).any()  # overdamped modes among them
    for x, y in zip(reference, compiled):
        np.testing.assert_array_equal(y, x)


@pytest.mark.parametrize("backend", BACKENDS)
def test_many_designs_in_blocks_and_threads(paper, backend):
    pick = np.arange(40000) % 9
    frequency, ratio = modal_analysis(paper.mass_kg[pick], paper.stiffness_N_m[pick], paper.damping_N_s_m[pick],
                                      backend=backend, threads=2)
    reference, reference_ratio = modal_analysis(paper.mass_kg, paper.stiffness_N_m, paper.damping_N_s_m,
                                                backend=backend)
    np.testing.assert_array_equal(frequency, reference[pick])
    np.testing.assert_array_equal(ratio, reference_ratio[pick])


def test_bad_input_is_refused():
    with pytest.raises(DoeInputError, match=r"mass_kg\[0, 0\] = 0 is outside"):
        modal_analysis([[0.0]], [[1.0]], [[1.0]])
