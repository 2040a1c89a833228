"""Frequency responses (doe.response.frf) against independent computations.

References, each written out here: a dense complex solve of eq. (1), a
time-domain simulation of a seat sine with scipy, the 1-DOF closed form, the
f -> 0 limits, passivity of the impedance.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from doe.response._chain import numba_available
from doe.model.body import body_models
from doe.errors import DoeInputError
from doe.response.frf import FRF_COLUMNS, FrequencyResponse, body_frf, frequency_grid, frequency_response, frf_table

needs_numba = pytest.mark.skipif(not numba_available(), reason="numba not installed")


@pytest.fixture(scope="module")
def paper():
    return body_models()


def eq1_matrices(m, k, c):
    """M, C, K of eq. (1) for one chain, written out row by row (head = row 0, k[-1] to the seat)."""
    n = len(m)
    mass, damping, stiffness = np.diag(m).astype(float), np.zeros((n, n)), np.zeros((n, n))
    for i in range(n):
        # mass i feels spring i (to i+1, or the seat for the last) and spring i-1 (from i-1)
        stiffness[i, i] = k[i] + (k[i - 1] if i > 0 else 0.0)
        damping[i, i] = c[i] + (c[i - 1] if i > 0 else 0.0)
        if i + 1 < n:
            stiffness[i, i + 1] = stiffness[i + 1, i] = -k[i]
            damping[i, i + 1] = damping[i + 1, i] = -c[i]
    return mass, damping, stiffness


def direct_solve(m, k, c, freq_hz):
    """STHT, AM, DPMI by solving (-w^2 M + j w C + K) X = F for a unit seat displacement (eq. 2d).

    The seat force is taken as the sum of the inertia forces, ``-w^2 sum m_i X_i`` (eq. 1
    summed over the masses: the internal forces cancel), which keeps its precision at low
    frequency; :func:`spring_force` gives the same force through K4, C4.
    """
    mass, damping, stiffness = eq1_matrices(m, k, c)
    out = np.empty((3, len(freq_hz)), dtype=complex)
    for j, f in enumerate(freq_hz):
        w = 2 * np.pi * f
        x = seat_driven_motion(mass, damping, stiffness, k[-1] + 1j * w * c[-1], w)
        seat_force = -w**2 * np.dot(m, x)
        out[:, j] = x[0], seat_force / (-w**2), seat_force / (1j * w)
    return out


def seat_driven_motion(mass, damping, stiffness, z_seat, w):
    force = np.zeros(len(mass), dtype=complex)
    force[-1] = z_seat  # (K4 + j w C4) X_seat with X_seat = 1
    return np.linalg.solve(-w**2 * mass + 1j * w * damping + stiffness, force)


def test_matches_direct_solve_of_eq1_for_the_paper_subjects(paper):
    freq = np.linspace(0.25, 30.0, 57)
    response = body_frf(paper, freq, backend="numpy")
    for i in range(paper.n_bodies):
        m, k, c = paper.mass_kg[i], paper.stiffness_N_m[i], paper.damping_N_s_m[i]
        expected = direct_solve(m, k, c, freq)
        for got, want in zip((response.stht[i], response.apparent_mass_kg[i], response.dpmi_N_s_m[i]), expected):
            np.testing.assert_allclose(got, want, rtol=1e-11)
        # The force the seat applies through K4, C4: (K4 + j w C4)(X_seat - X4) = AM a_seat.
        w = 2 * np.pi * freq
        z_seat = k[-1] + 1j * w * c[-1]
        x_last = np.array([seat_driven_motion(*eq1_matrices(m, k, c), z, wj)[-1] for z, wj in zip(z_seat, w)])
        np.testing.assert_allclose(z_seat * (1 - x_last), -w**2 * response.apparent_mass_kg[i], rtol=1e-10)


def simulate_seat_sine(m, k, c, freq_hz, periods_settle=None):
    """Steady-state phasors (head accel, seat force) of eq. (1) driven by x_s = sin(w t), by integration."""
    mass, damping, stiffness = eq1_matrices(m, k, c)
    n = len(m)
    w = 2 * np.pi * freq_hz
    inv_mass = 1.0 / m

    def rhs(t, y):
        x, v = y[:n], y[n:]
        force = np.zeros(n)
        force[-1] = k[-1] * np.sin(w * t) + c[-1] * w * np.cos(w * t)
        return np.concatenate([v, inv_mass * (force - damping @ v - stiffness @ x)])

    # Slowest decay of these chains is ~5/s: 6 s leaves transients below 1e-12.
    t_end = np.ceil(6.0 * freq_hz) / freq_hz
    t_fit = np.linspace(t_end - 2.0 / freq_hz, t_end, 801)
    sol = solve_ivp(rhs, (0.0, t_end), np.zeros(2 * n), method="DOP853", rtol=1e-12, atol=1e-14,
                    t_eval=t_fit, max_step=0.05 / freq_hz)
    x, v = sol.y[:n], sol.y[n:]
    x_s, v_s = np.sin(w * t_fit), w * np.cos(w * t_fit)
    head_accel = inv_mass[0] * (-damping[0] @ v - stiffness[0] @ x)
    seat_force = k[-1] * (x_s - x[-1]) + c[-1] * (v_s - v[-1])
    basis = np.column_stack([np.cos(w * t_fit), np.sin(w * t_fit)])

    def phasor(signal):  # s(t) = Re(S e^{jwt}) = Re S cos - Im S sin
        (p, q), *_ = np.linalg.lstsq(basis, signal, rcond=None)
        return p - 1j * q

    seat_accel = -w**2 * (-1j)  # x_s = sin(wt) = Re(-j e^{jwt})
    return phasor(head_accel) / seat_accel, phasor(seat_force) / seat_accel


@pytest.mark.parametrize("freq_hz", [1.0, 2.3, 6.0, 15.0])
def test_matches_time_domain_simulation(paper, freq_hz):
    i = 0
    stht, am = simulate_seat_sine(paper.mass_kg[i], paper.stiffness_N_m[i], paper.damping_N_s_m[i], freq_hz)
    response = body_frf(paper.take([i]), [freq_hz])
    np.testing.assert_allclose(response.stht[0, 0], stht, rtol=1e-7)
    np.testing.assert_allclose(response.apparent_mass_kg[0, 0], am, rtol=1e-7)
    np.testing.assert_allclose(response.dpmi_N_s_m[0, 0], 1j * 2 * np.pi * freq_hz * am, rtol=1e-7)


def test_low_frequency_limits(paper):
    response = body_frf(paper, [0.0, 1e-4])
    total = paper.total_mass_kg
    np.testing.assert_allclose(response.apparent_mass_kg[:, 0], total, rtol=1e-15)
    np.testing.assert_allclose(response.stht[:, 0], 1.0, rtol=1e-15)
    np.testing.assert_array_equal(response.dpmi_N_s_m[:, 0], 0.0)
    np.testing.assert_allclose(response.apparent_mass_kg[:, 1], total, rtol=1e-6)
    np.testing.assert_allclose(response.stht[:, 1], 1.0, rtol=1e-6)
    np.testing.assert_allclose(response.dpmi_N_s_m[:, 1], 1j * 2 * np.pi * 1e-4 * total, rtol=1e-6)


def test_one_mass_closed_form():
    m, k, c = 12.0, 3.0e4, 250.0
    freq = np.linspace(0.0, 25.0, 101)
    w = 2 * np.pi * freq
    stht = (k + 1j * w * c) / (k - w**2 * m + 1j * w * c)
    response = frequency_response([[m]], [[k]], [[c]], freq)
    np.testing.assert_allclose(response.stht[0], stht, rtol=1e-13)
    np.testing.assert_allclose(response.apparent_mass_kg[0], m * stht, rtol=1e-13)  # F = m a_mass
    np.testing.assert_allclose(response.dpmi_N_s_m[0], 1j * w * m * stht, rtol=1e-13, atol=1e-12)


chains = st.integers(min_value=1, max_value=7).flatmap(lambda n: st.tuples(
    st.lists(st.floats(0.5, 60.0), min_size=n, max_size=n),
    st.lists(st.floats(1e3, 5e5), min_size=n, max_size=n),
    st.lists(st.floats(0.0, 5e3), min_size=n, max_size=n),
))


@settings(max_examples=60, deadline=None)
@given(chains, st.lists(st.floats(0.01, 50.0), min_size=1, max_size=5))
def test_property_direct_solve_and_passivity(chain, freq):
    m, k, c = (np.asarray(a) for a in chain)
    response = frequency_response(m[None], k[None], c[None], freq, backend="numpy")
    expected = direct_solve(m, k, c, freq)
    got = (response.stht[0], response.apparent_mass_kg[0], response.dpmi_N_s_m[0])
    for g, e in zip(got, expected):
        np.testing.assert_allclose(g, e, rtol=1e-8, atol=1e-12 * np.abs(e).max())
    # A passive body absorbs power: Re(DPMI) >= 0 (zero without dampers).
    dpmi = response.dpmi_N_s_m[0]
    assert np.all(dpmi.real >= -1e-9 * np.abs(dpmi))


@needs_numba
@settings(max_examples=30, deadline=None)
@given(chains)
def test_property_numba_agrees_with_numpy(chain):
    m, k, c = (np.asarray(a)[None] for a in chain)
    freq = np.linspace(0.0, 40.0, 33)
    a = frequency_response(m, k, c, freq, backend="numpy")
    b = frequency_response(m, k, c, freq, backend="numba")
    for x, y in ((a.stht, b.stht), (a.apparent_mass_kg, b.apparent_mass_kg), (a.dpmi_N_s_m, b.dpmi_N_s_m)):
        np.testing.assert_allclose(y, x, rtol=1e-12, atol=1e-300)


@needs_numba
def test_numba_agrees_with_numpy_on_many_designs(paper):
    rng = np.random.default_rng(3)
    pick = rng.integers(0, 9, 3000)
    factors = rng.lognormal(0.0, 0.3, (3, 3000, 4))
    m, k, c = paper.mass_kg[pick] * factors[0], paper.stiffness_N_m[pick] * factors[1], paper.damping_N_s_m[pick] * factors[2]
    freq = np.geomspace(0.1, 50, 97)
    a = frequency_response(m, k, c, freq, backend="numpy")
    b = frequency_response(m, k, c, freq, backend="numba")
    for x, y in ((a.stht, b.stht), (a.apparent_mass_kg, b.apparent_mass_kg), (a.dpmi_N_s_m, b.dpmi_N_s_m)):
        assert np.max(np.abs(y - x) / np.abs(x)) < 1e-12


def test_per_design_frequencies_and_out_buffer(paper):
    freq = np.outer(np.arange(1, 10), [0.5, 1.0, 2.0])  # one row per subject
    response = body_frf(paper, freq)
    for i in range(9):
        np.testing.assert_allclose(response.stht[i], body_frf(paper.take([i]), freq[i]).stht[0], rtol=1e-15)
    out = FrequencyResponse(freq, *(np.zeros((9, 3), dtype=complex) for _ in range(3)))
    filled = frequency_response(paper.mass_kg, paper.stiffness_N_m, paper.damping_N_s_m, freq, out=out)
    assert filled.stht is out.stht
    np.testing.assert_array_equal(out.apparent_mass_kg, response.apparent_mass_kg)
    with pytest.raises(DoeInputError, match="out"):
        frequency_response(paper.mass_kg, paper.stiffness_N_m, paper.damping_N_s_m, freq[:, :2], out=out)


def test_frf_table_is_tidy(paper):
    freq = np.linspace(0.5, 20.0, 7)
    table = frf_table(paper, freq)
    assert list(table.columns) == ["subject", *FRF_COLUMNS]
    assert len(table) == 9 * 7
    assert list(table.subject.unique()) == list(paper.labels)
    response = body_frf(paper, freq)
    np.testing.assert_allclose(table.am_mag_kg.to_numpy(), np.abs(response.apparent_mass_kg).ravel())
    np.testing.assert_allclose(table.dpmi_phase_deg.to_numpy(), np.angle(response.dpmi_N_s_m, deg=True).ravel())
    assert table.stht_phase_deg.between(-180, 180).all()


@pytest.mark.parametrize("bad, fragment", [
    (dict(mass_kg=[[1.0, -2.0]]), "mass_kg[0, 1] = -2 is outside"),
    (dict(stiffness_N_m=[[1e4, np.inf]]), "stiffness_N_m[0, 1] = inf"),
    (dict(damping_N_s_m=[[10.0, -1.0]]), "damping_N_s_m[0, 1] = -1 is outside"),
    (dict(damping_N_s_m=[[10.0, 1.0, 1.0]]), "share one (n, N) shape"),
    (dict(freq_hz=[1.0, -3.0]), "freq_hz = -3.0"),
    (dict(freq_hz=[np.nan]), "freq_hz = nan"),
    (dict(backend="fortran"), "unknown backend 'fortran'"),
])
def test_bad_input_is_refused_with_its_value(bad, fragment):
    args = dict(mass_kg=[[10.0, 20.0]], stiffness_N_m=[[1e4, 2e4]], damping_N_s_m=[[10.0, 20.0]], freq_hz=[1.0])
    args.update(bad)
    with pytest.raises(DoeInputError) as info:
        frequency_response(**args)
    assert fragment in str(info.value)


def test_frequency_grid():
    np.testing.assert_allclose(frequency_grid(0.5, 20, 4, "log"), 0.5 * 40 ** (np.arange(4) / 3))
    np.testing.assert_allclose(frequency_grid(0, 20, 5), [0, 5, 10, 15, 20])
    for args, fragment in (((5, 1, 10), "fmin_hz = 5"), ((0, 20, 10, "log"), "fmin_hz = 0"),
                           ((1, 20, 1), "points = 1"), ((1, np.inf, 3), "fmax_hz = inf")):
        with pytest.raises(DoeInputError, match=fragment):
            frequency_grid(*args)


def test_numpy_path_works_without_numba():
    code = ("import sys; sys.modules['numba'] = None\n"
            "import numpy as np\n"
            "from doe.response import _chain\n"
            "from doe.response.frf import frequency_response\n"
            "from doe.errors import DoeInputError\n"
            "assert _chain.resolve_backend('auto') == 'numpy'\n"
            "r = frequency_response([[10.0]], [[1e4]], [[50.0]], [0.0, 1.0])\n"
            "assert abs(r.apparent_mass_kg[0, 0] - 10.0) < 1e-12\n"
            "try:\n    frequency_response([[10.0]], [[1e4]], [[50.0]], [1.0], backend='numba')\n"
            "except DoeInputError as exc:\n    print('refused:', exc)\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "refused: backend 'numba' requested but numba does not import" in result.stdout


@needs_numba
def test_kernel_cache_checksum_matches_the_shared_recursions():
    # Cached kernels embed doe/response/_recursion.py; they are used only while its checksum is the one
    # recorded in doe/response/_numba_kernels.py (update RECURSION_SOURCE_SHA256 after editing _recursion.py).
    import hashlib
    from pathlib import Path

    from doe.response import _numba_kernels, _recursion
    digest = hashlib.sha256(Path(_recursion.__file__).read_bytes()).hexdigest()
    assert _numba_kernels.RECURSION_SOURCE_SHA256 == digest, f"set RECURSION_SOURCE_SHA256 = {digest!r}"
    assert _numba_kernels.CACHE


def _package_imports(path):
    """Modules of doe.response a source file imports (module level and inside functions), by file stem."""
    import ast

    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                found.add(node.module.split(".")[0])
            else:
                found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level > 1:
            found.add("..")  # above doe.response
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("doe"):
            found.add(node.module)
    return found


def test_the_kernels_are_leaves_and_the_solvers_import_no_circle():
    # Issue 24: the compiled kernel imports nothing above it, and frf, general and modes form no circle.
    from pathlib import Path

    import doe.response

    folder = Path(doe.response.__file__).parent
    imports = {path.stem: _package_imports(path) for path in folder.glob("*.py")}
    assert imports["_recursion"] == set()
    assert imports["_numba_kernels"] == {"_recursion", "_kernel_cache"}
    assert imports["_numba_peaks"] == {"_numba_kernels", "_hermite"}
    assert imports["_hermite"] == set()
    assert imports["_kernel_cache"] == set()
    assert "_chain" not in imports["_numba_lumped"]

    def reaches(start, goal, seen=()):
        return any(step == goal or (step not in seen and step in imports and reaches(step, goal, seen + (step,)))
                   for step in imports.get(start, ()))

    for module in ("_chain", "_numba_kernels", "_recursion", "frf", "general", "modes", "metrics"):
        assert not reaches(module, module), f"{module} imports itself through a circle"


def exact_chain_response(m, k, c, omega):
    """STHT and AM of one chain at ``omega`` (rad/s) in exact rational arithmetic (complex as pairs of Fractions).

    The continued fraction of doe.response._chain written independently: ``r_i = z_i / (z_i - w^2 mu_i)``,
    ``mu_{i+1} = m_{i+1} + r_i mu_i``, STHT = prod r_i, AM = r_{N-1} mu_{N-1}; every float input is
    taken exactly (Fraction of its binary value), so the only rounding is the final conversion.
    """
    from fractions import Fraction

    def mul(a, b):
        return a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0]

    def div(a, b):
        norm = b[0] * b[0] + b[1] * b[1]
        return (a[0] * b[0] + a[1] * b[1]) / norm, (a[1] * b[0] - a[0] * b[1]) / norm

    w = Fraction(float(omega))
    zero = Fraction(0)
    mu, stht, am = (Fraction(float(m[0])), zero), (Fraction(1), zero), None
    for i in range(len(m)):
        z = (Fraction(float(k[i])), w * Fraction(float(c[i])))
        r = div(z, (z[0] - w * w * mu[0], z[1] - w * w * mu[1]))
        stht, am = mul(stht, r), mul(r, mu)
        if i + 1 < len(m):
            mu = (Fraction(float(m[i + 1])) + am[0], am[1])
    return complex(float(stht[0]), float(stht[1])), complex(float(am[0]), float(am[1]))


@pytest.mark.parametrize("backend", ["numpy", pytest.param("numba", marks=needs_numba)])
def test_every_response_is_within_1e_12_of_exact_rational_arithmetic(paper, backend):
    # The paper's nine subjects and random bodies over the factor bounds (0.1-10 x every element),
    # 0-40 Hz with the resonances inside, against the exact value of the same recursion.
    rng = np.random.default_rng(24)
    scale = np.exp(rng.uniform(np.log(0.1), np.log(10.0), (3, 12, paper.n_masses)))
    base = rng.integers(0, paper.n_bodies, 12)
    m = np.vstack([paper.mass_kg, paper.mass_kg[base] * scale[0]])
    k = np.vstack([paper.stiffness_N_m, paper.stiffness_N_m[base] * scale[1]])
    c = np.vstack([paper.damping_N_s_m, paper.damping_N_s_m[base] * scale[2]])
    freq = np.concatenate([[0.0], np.geomspace(0.05, 40.0, 23)])
    response = frequency_response(m, k, c, freq, backend=backend)
    omega = 2.0 * np.pi * freq
    worst = 0.0
    for d in range(m.shape[0]):
        for j, w in enumerate(omega):
            stht, am = exact_chain_response(m[d], k[d], c[d], w)
            dpmi = 1j * w * am
            for got, exact in ((response.stht[d, j], stht), (response.apparent_mass_kg[d, j], am),
                               (response.dpmi_N_s_m[d, j], dpmi)):
                worst = max(worst, abs(got - exact) / abs(exact) if exact != 0 else abs(got))
    assert worst < 1e-12


def test_mass_transmissibility_is_the_direct_solve_of_every_mass(paper):
    # Every mass's motion over the seat, from the dense solve of eq. (1) with a unit seat motion.
    freq = np.linspace(0.0, 25.0, 41)
    response = body_frf(paper, freq, backend="numpy", mass_transmissibility=True)
    assert response.mass_transmissibility.shape == (paper.n_bodies, paper.n_masses, freq.size)
    np.testing.assert_allclose(response.mass_transmissibility[:, 0], response.stht, rtol=1e-13)
    matrices = [eq1_matrices(paper.mass_kg[i], paper.stiffness_N_m[i], paper.damping_N_s_m[i])
                for i in range(paper.n_bodies)]
    for i, (mass, damping, stiffness) in enumerate(matrices):
        k, c = paper.stiffness_N_m[i], paper.damping_N_s_m[i]
        for j, f in enumerate(freq):
            w = 2 * np.pi * f
            expected = seat_driven_motion(mass, damping, stiffness, k[-1] + 1j * w * c[-1], w)
            np.testing.assert_allclose(response.mass_transmissibility[i, :, j], expected, rtol=1e-11)
    assert body_frf(paper, freq).mass_transmissibility is None  # only on request


@needs_numba
def test_cached_kernels_compiled_from_other_kernel_files_are_deleted(tmp_path):
    # numba keys a cached function by its signature and the time stamp of the file defining it, not by the
    # flags or the file that compiles it: a changed kernel file must clear the cache (doe.response._kernel_cache).
    import shutil
    from pathlib import Path

    from doe.response import _kernel_cache

    here = Path(_kernel_cache.__file__).parent
    for name in _kernel_cache.KERNEL_FILES:
        shutil.copy(here / name, tmp_path / name)
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    stale = cache / "_chain.chain_response-12.py311.nbi"
    stale.write_bytes(b"compiled from other flags")
    (cache / "_chain.cpython-311.pyc").write_bytes(b"bytecode")
    assert _kernel_cache.refresh_cache(tmp_path) and not stale.exists()  # no stamp yet: cleared
    assert (cache / "_chain.cpython-311.pyc").exists()  # only numba's files go
    stale.write_bytes(b"compiled from these files")
    assert _kernel_cache.refresh_cache(tmp_path) and stale.exists()  # same files: kept
    kernels = tmp_path / "_numba_kernels.py"
    kernels.write_text(kernels.read_text().replace('error_model="numpy"', 'error_model="python"'))
    assert _kernel_cache.refresh_cache(tmp_path) and not stale.exists()  # a kernel file changed: cleared
    (tmp_path / "__pycache__").rename(tmp_path / "gone")
    (tmp_path / "__pycache__").write_text("a file where the cache folder should be")
    assert not _kernel_cache.refresh_cache(tmp_path)  # cannot be written: no caching at all
