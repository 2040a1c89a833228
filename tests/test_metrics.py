"""Summary metrics (doe.response.metrics): exact peaks, edge flags, first mode, chunking, validation.

References: dense frequency grids evaluated with doe.response.frf (which tests/test_frf.py
checks against a direct solve of eq. 1), the 1-DOF closed forms, doe.response.modes.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from doe.response._chain import numba_available
from doe.model.body import body_models
from doe.errors import DoeInputError
from doe.response.frf import body_frf, frequency_response
from doe.response.metrics import EDGE_FLAG_COLUMNS, FLAG_COLUMNS, METRIC_COLUMNS, body_metrics, compute_metrics
from doe.response.modes import modal_analysis

PEAKS = (("peak_stht", "peak_stht_hz", "peak_stht_at_edge", "stht"),
         ("peak_am_kg", "resonance_hz", "peak_am_at_edge", "apparent_mass_kg"),
         ("peak_dpmi_N_s_m", "peak_dpmi_hz", "peak_dpmi_at_edge", "dpmi_N_s_m"))


@pytest.fixture(scope="module")
def paper():
    return body_models()


@pytest.fixture(scope="module")
def paper_study(paper):
    """The paper's study designs: nine subjects x K4 at 0.5, 1, 1.5 x dampers at 0.5, 1, 1.5."""
    models = [paper.scaled(stiffness_scale=[1, 1, 1, k4], damping_scale=cs) for k4 in (0.5, 1, 1.5)
              for cs in (0.5, 1, 1.5)]
    return tuple(np.concatenate([getattr(x, name) for x in models])
                 for name in ("mass_kg", "stiffness_N_m", "damping_N_s_m"))


def test_columns(paper):
    assert METRIC_COLUMNS == ("peak_stht", "peak_stht_hz", "peak_am_kg", "resonance_hz", "peak_dpmi_N_s_m",
                              "peak_dpmi_hz", "static_mass_kg", "f1_hz", "zeta1")
    table = body_metrics(paper)
    assert list(table.columns) == ["subject", *METRIC_COLUMNS, *FLAG_COLUMNS]
    assert FLAG_COLUMNS == EDGE_FLAG_COLUMNS + ("f1_overdamped",)
    assert list(table.subject) == list(paper.labels)
    assert table[list(FLAG_COLUMNS)].dtypes.eq(bool).all()


def test_coarse_and_dense_grids_agree_for_the_paper_subjects(paper):
    coarse = body_metrics(paper, grid_points=64)
    dense = body_metrics(paper, grid_points=100_000)
    for value, freq, flag, _ in PEAKS:
        np.testing.assert_allclose(coarse[freq], dense[freq], rtol=0, atol=1e-6)
        np.testing.assert_allclose(coarse[value], dense[value], rtol=1e-12)
        assert coarse[flag].equals(dense[flag])


@pytest.mark.parametrize("grid_points", [25, 64])  # 25: the fewest accepted over 0.5-20 Hz
def test_refined_peak_beats_every_dense_sample(paper_study, grid_points):
    m, k, c = paper_study
    metrics = compute_metrics(m, k, c, grid_points=grid_points)
    freq = np.geomspace(0.5, 20.0, 100_000)
    response = frequency_response(m, k, c, freq)
    for value, peak_hz, _, attribute in PEAKS:
        magnitude = np.abs(getattr(response, attribute))
        dense_max = magnitude.max(axis=1)
        assert np.all(metrics[value] >= dense_max * (1 - 1e-13))
        # ... and the dense grid comes within its own resolution of it, at the same place
        np.testing.assert_allclose(metrics[value], dense_max, rtol=1e-7)
        np.testing.assert_allclose(metrics[peak_hz], freq[magnitude.argmax(axis=1)], rtol=1e-4)


def test_peak_is_a_stationary_point_of_the_response(paper):
    metrics = compute_metrics(paper.mass_kg, paper.stiffness_N_m, paper.damping_N_s_m)
    for value, peak_hz, flag, attribute in PEAKS:
        inside = ~metrics[flag]
        f = metrics[peak_hz][inside]
        step = 1e-4 * f
        around = [np.abs(getattr(body_frf(paper.take(np.flatnonzero(inside)), np.column_stack([f - step, f, f + step])),
                                 attribute)).T]
        low, mid, high = around[0]
        np.testing.assert_allclose(mid, metrics[value][inside], rtol=1e-14)
        assert np.all((mid >= low) & (mid >= high))
        # centred difference of |H| at the peak vanishes to second order
        assert np.all(np.abs(high - low) <= 1e-9 * mid)


@pytest.mark.parametrize("zeta", [0.05, 0.2, 0.5])
def test_one_mass_transmissibility_peak_closed_form(zeta):
    # Base-excited 1-DOF: |T|^2 = (1 + (2 zeta r)^2) / ((1 - r^2)^2 + (2 zeta r)^2) peaks at
    # r^2 = (sqrt(1 + 8 zeta^2) - 1) / (4 zeta^2), r = w / w_n.
    m, k = 10.0, 4.0e4
    c = 2 * zeta * np.sqrt(k * m)
    r_sq = (np.sqrt(1 + 8 * zeta**2) - 1) / (4 * zeta**2)
    f_peak = np.sqrt(r_sq * k / m) / (2 * np.pi)
    peak = np.sqrt((1 + 4 * zeta**2 * r_sq) / ((1 - r_sq) ** 2 + 4 * zeta**2 * r_sq))
    metrics = compute_metrics([[m]], [[k]], [[c]])
    np.testing.assert_allclose(metrics["peak_stht_hz"], f_peak, rtol=1e-12)
    np.testing.assert_allclose(metrics["peak_stht"], peak, rtol=1e-13)
    # AM = m STHT for one mass: same peak frequency, m times higher
    np.testing.assert_allclose(metrics["resonance_hz"], f_peak, rtol=1e-12)
    np.testing.assert_allclose(metrics["peak_am_kg"], m * peak, rtol=1e-13)
    assert not metrics["peak_stht_at_edge"][0] and not metrics["peak_am_at_edge"][0]


def test_band_ending_below_the_resonance_flags_the_edge(paper):
    low = body_metrics(paper, fmin_hz=0.5, fmax_hz=1.5)
    assert low.peak_am_at_edge.all() and low.peak_stht_at_edge.all()
    np.testing.assert_array_equal(low.resonance_hz, 1.5)
    expected = np.abs(body_frf(paper, [1.5]).apparent_mass_kg[:, 0])
    np.testing.assert_allclose(low.peak_am_kg, expected, rtol=1e-14)
    # One mass, f_n = 5 Hz: above sqrt(2) f_n its transmissibility only falls.
    m, k, zeta = 10.0, 10.0 * (2 * np.pi * 5.0) ** 2, 0.1
    c = 2 * zeta * np.sqrt(k * m)
    high = compute_metrics([[m]], [[k]], [[c]], fmin_hz=10.0, fmax_hz=20.0)
    assert high["peak_stht_at_edge"][0] and high["peak_stht_hz"][0] == 10.0
    w = 2 * np.pi * 10.0
    np.testing.assert_allclose(high["peak_stht"], abs((k + 1j * w * c) / (k - w**2 * m + 1j * w * c)), rtol=1e-14)
    # A band around the resonance: nothing on an edge.
    around = body_metrics(paper, fmin_hz=1.0, fmax_hz=5.0)
    assert not around.peak_am_at_edge.any() and not around.peak_stht_at_edge.any()


def test_edge_flag_is_true_only_where_the_response_rises_out_of_the_band(paper):
    metrics = body_metrics(paper)
    for value, peak_hz, flag, attribute in PEAKS:
        edge = metrics[flag].to_numpy()
        np.testing.assert_array_equal(np.isin(metrics[peak_hz][edge], [0.5, 20.0]), True)
        f = metrics[peak_hz][edge].to_numpy()
        outside = np.where(f == 20.0, f * 1.001, f / 1.001)
        beyond = np.abs(getattr(body_frf(paper.take(np.flatnonzero(edge)), outside[:, None]), attribute))[:, 0]
        assert np.all(beyond > metrics[value][edge])


def test_static_mass_and_first_mode(paper):
    metrics = compute_metrics(paper.mass_kg, paper.stiffness_N_m, paper.damping_N_s_m)
    np.testing.assert_allclose(metrics["static_mass_kg"], paper.total_mass_kg, rtol=1e-15)
    frequency, ratio = modal_analysis(paper.mass_kg, paper.stiffness_N_m, paper.damping_N_s_m)
    np.testing.assert_array_equal(metrics["f1_hz"], frequency[:, 0])
    np.testing.assert_array_equal(metrics["zeta1"], ratio[:, 0])


def test_chunking_does_not_change_results(paper_study):
    m, k, c = paper_study
    whole = compute_metrics(m, k, c)
    pieces = compute_metrics(m, k, c, chunk_size=7)
    for name in METRIC_COLUMNS + EDGE_FLAG_COLUMNS:
        np.testing.assert_array_equal(pieces[name], whole[name])


@pytest.mark.skipif(not numba_available(), reason="numba not installed")
def test_numba_and_numpy_backends_agree(paper_study):
    m, k, c = paper_study
    a = compute_metrics(m, k, c, backend="numpy")
    b = compute_metrics(m, k, c, backend="numba")
    for name in METRIC_COLUMNS:
        np.testing.assert_allclose(b[name], a[name], rtol=1e-12)
    for name in EDGE_FLAG_COLUMNS:
        np.testing.assert_array_equal(b[name], a[name])


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 6).flatmap(lambda n: st.tuples(
    st.lists(st.floats(1.0, 40.0), min_size=n, max_size=n),
    st.lists(st.floats(5e3, 3e5), min_size=n, max_size=n),
    st.lists(st.floats(50.0, 3e3), min_size=n, max_size=n))),
    st.floats(0.2, 5.0), st.floats(1.5, 10.0))
def test_property_peaks_lie_in_band_above_every_grid_sample(chain, fmin, ratio):
    m, k, c = (np.asarray(a)[None] for a in chain)
    fmax = fmin * ratio
    metrics = compute_metrics(m, k, c, fmin_hz=fmin, fmax_hz=fmax, grid_points=24)
    grid = np.geomspace(fmin, fmax, 24)
    response = frequency_response(m, k, c, grid)
    for value, peak_hz, flag, attribute in PEAKS:
        assert fmin <= metrics[peak_hz][0] <= fmax
        assert metrics[value][0] >= np.abs(getattr(response, attribute)).max() * (1 - 1e-13)
        if metrics[flag][0]:
            assert metrics[peak_hz][0] in (fmin, fmax)
    np.testing.assert_allclose(metrics["static_mass_kg"], m.sum(), rtol=1e-15)


@pytest.mark.parametrize("options, fragment", [
    (dict(fmin_hz=5.0, fmax_hz=2.0), "fmin_hz = 5.0 must be below fmax_hz = 2.0"),
    (dict(fmin_hz=0.0), "fmin_hz = 0.0 must be finite and positive"),
    (dict(fmin_hz=-1.0), "fmin_hz = -1.0"),
    (dict(fmax_hz=np.inf), "fmax_hz = inf"),
    (dict(fmax_hz=np.nan), "fmax_hz = nan"),
    (dict(fmax_hz="high"), "fmax_hz = 'high' is not a number"),
    (dict(grid_points=2), "grid_points = 2"),
    (dict(chunk_size=0), "chunk_size = 0"),
])
def test_bad_options_are_refused_with_their_value(paper, options, fragment):
    with pytest.raises(DoeInputError) as info:
        compute_metrics(paper.mass_kg, paper.stiffness_N_m, paper.damping_N_s_m, **options)
    assert fragment in str(info.value)


#: Two bodies inside the factor bounds of doe.limits (every element of a paper subject scaled within
#: 0.1-10), found by a search of 60 000 such bodies against a 4000-point grid: a light mode (zeta 0.014)
#: at 18.1 Hz and at 19.3 Hz whose DPMI maximum lies within the last grid steps below 20 Hz, with the
#: antiresonance after it and the DPMI rising again to the band edge. Before issue 20 item 4 both DPMI
#: peaks were reported at the 20 Hz edge, 0.25 % and 1.25 % below the true maximum.
HIDDEN_DPMI_PEAKS = (
    ([19.64828875806127, 91.59027639532722, 5.167084381086763, 119.62731963575497],
     [208830.44372611772, 11962.107127236422, 7565.327685756946, 35829.94847323483],
     [24.52263522967295, 978.183351536995, 10199.502900310865, 4382.251040605973]),
    ([106.5454466322483, 51.58585756051856, 8.639710238378473, 28.399247445123766],
     [503139.65359684656, 16030.232321076848, 28947.714076200962, 253437.1510520712],
     [9.709205227310004, 250.6808216431, 4244.877582915586, 37750.629213113236]),
)


def _dense_peaks(m, k, c, points=40_000):
    """Max |STHT|, |AM|, |DPMI| of every chain on a dense log grid over 0.5-20 Hz (and its frequencies)."""
    freq = np.geomspace(0.5, 20.0, points)
    response = frequency_response(m, k, c, freq, backend="numpy")
    out = {}
    for value, hz, _, attr in PEAKS:
        magnitude = np.abs(getattr(response, attr))
        out[value], out[hz] = magnitude.max(axis=1), freq[magnitude.argmax(axis=1)]
    return out


@pytest.mark.parametrize("backend", ["numpy", pytest.param("numba", marks=pytest.mark.skipif(
    not numba_available(), reason="numba not installed"))])
def test_every_peak_is_refined_even_beside_an_edge_peak(backend):
    # Issue 20 item 4: a maximum of the DPMI a grid step below the band edge, behind an antiresonance,
    # was taken at the edge; every peak equals the dense search (to its resolution) and is never below it.
    m, k, c = (np.array([body[i] for body in HIDDEN_DPMI_PEAKS]) for i in range(3))
    metrics = compute_metrics(m, k, c, backend=backend)
    dense = _dense_peaks(m, k, c)
    for value, hz, flag, _ in PEAKS:
        assert np.all(metrics[value] >= dense[value] * (1 - 1e-13)), value
        np.testing.assert_allclose(metrics[value], dense[value], rtol=2e-6, err_msg=value)  # the grid step
        np.testing.assert_allclose(metrics[hz], dense[hz], rtol=2e-4, err_msg=hz)
    assert not metrics["peak_dpmi_at_edge"].any()
    np.testing.assert_allclose(metrics["peak_dpmi_hz"], [18.1147, 19.3282], atol=1e-4)


def test_peaks_equal_the_dense_search_over_the_factor_bounds():
    # 600 bodies with every element of a paper subject scaled by 0.1-10 (doe.limits), seeded.
    paper = body_models()
    rng = np.random.default_rng(2020)
    subject = rng.integers(0, paper.n_bodies, 600)
    scale = np.exp(rng.uniform(np.log(0.1), np.log(10.0), (3, 600, paper.n_masses)))
    m, k, c = (getattr(paper, name)[subject] * s for name, s in
               zip(("mass_kg", "stiffness_N_m", "damping_N_s_m"), scale))
    metrics = compute_metrics(m, k, c)
    dense = _dense_peaks(m, k, c, points=20_000)
    for value, hz, _, attr in PEAKS:
        # never below a dense sample, and a value the response really takes at the reported frequency
        assert np.all(metrics[value] >= dense[value] * (1 - 1e-13)), value
        at_peak = np.abs(getattr(frequency_response(m, k, c, metrics[hz][:, None], backend="numpy"), attr))[:, 0]
        np.testing.assert_allclose(metrics[value], at_peak, rtol=1e-12, err_msg=value)
        np.testing.assert_allclose(metrics[value], dense[value], rtol=1e-4, err_msg=value)  # the dense step


@pytest.mark.skipif(not numba_available(), reason="numba not installed")
@pytest.mark.parametrize("band", [(0.5, 20.0), (1.0, 80.0), (0.1, 5.0)])
def test_compiled_peak_search_equals_the_numpy_search(band):
    # doe.response._numba_peaks is metrics._peaks (the numpy reference) compiled per design: given the same
    # modes, grid scan and compiled jets, every peak, frequency and flag is the same number. 2000 bodies of a
    # paper subject's elements scaled by 0.1-10 (doe.limits) and the paper's subjects, seeded.
    from doe.response import metrics

    paper = body_models()
    rng = np.random.default_rng(24)
    subject = rng.integers(0, paper.n_bodies, 2000)
    scale = np.exp(rng.uniform(np.log(0.1), np.log(10.0), (3, 2000, paper.n_masses)))
    system = metrics.ChainSystem(*(np.concatenate([getattr(paper, name), getattr(paper, name)[subject] * s])
                                   for name, s in zip(("mass_kg", "stiffness_N_m", "damping_N_s_m"), scale)),
                                 "numba")
    omega_grid = 2.0 * np.pi * np.geomspace(*band, metrics.check_grid_points(None, *band))
    frequency, ratio = system.modes(parallel=True)
    sq_grid = np.empty((3, system.n, omega_grid.size))
    system.fill_squared_magnitudes(omega_grid, sq_grid, parallel=True)
    reference = metrics._peaks(system, frequency, ratio, omega_grid, sq_grid, parallel=True)
    compiled = metrics._compiled_peaks(system, frequency, ratio, omega_grid, sq_grid, parallel=True)
    assert sum(flag.sum() for _, _, flag in reference) > 0  # some edge peaks among them
    for (peak, omega, flag), (peak_c, omega_c, flag_c) in zip(reference, compiled):
        np.testing.assert_array_equal(peak_c, peak)
        np.testing.assert_array_equal(omega_c, omega)
        np.testing.assert_array_equal(flag_c, flag)


#: A body inside the factor bounds of doe.limits (a paper subject's elements scaled within 0.1-10) whose AM
#: resonance (1.25-1.33 Hz) lies between a nearly critically damped mode (0.1 Hz, zeta 0.9994) and a
#: heavier oscillation (3.9 Hz, zeta 0.34): as K4 grows by 10 %, the pole nearest j 2 pi resonance_hz
#: passes from the one to the other.
SWITCHING_BODY = ([3.5127396527544996, 2.6481307282192854, 11.349612622298347, 86.4990866328074],
                  [742911.7317510401, 66622.11259324667, 11346.413986247555, 11455.497456925885],
                  [14.361380225101337, 3886.483132042953, 224.13978450445646, 2339.300382631683])


def test_f1_switches_modes_only_where_two_poles_are_equally_near_the_resonance():
    # Issue 20 item 4: f1_hz and zeta1 name a mode, so they jump where the dominating mode changes; the
    # column definitions say exactly where: two poles equally distant from j 2 pi resonance_hz.
    from doe.response import metrics as module

    m, k, c = (np.array(a, dtype=float) for a in SWITCHING_BODY)

    def at(scale):
        stiffness = k.copy()
        stiffness[3] *= scale
        return compute_metrics(m[None], stiffness[None], c[None]), stiffness

    low, high = 1.05, 1.10
    assert at(low)[0]["f1_hz"][0] < 0.1 < 3.9 < at(high)[0]["f1_hz"][0]
    for _ in range(45):  # bisect the switch to 1e-14 in the K4 scale
        middle = 0.5 * (low + high)
        low, high = (middle, high) if at(middle)[0]["f1_hz"][0] < 1.0 else (low, middle)
    below, above = at(low)[0], at(high)[0]
    # the resonance does not move, the named mode does
    assert abs(above["resonance_hz"][0] - below["resonance_hz"][0]) < 1e-9
    assert above["f1_hz"][0] - below["f1_hz"][0] > 3.0
    # and there the two poles are equally near j 2 pi resonance_hz (to the bisection's resolution)
    freq, ratio = modal_analysis(m[None], at(low)[1][None], c[None])
    omega_d = 2 * np.pi * freq[0, :2]
    sigma = ratio[0, :2] * omega_d / np.sqrt(1 - ratio[0, :2] ** 2)
    distance = np.hypot(sigma, omega_d - 2 * np.pi * below["resonance_hz"][0])
    assert abs(distance[0] - distance[1]) < 1e-9 * distance.max()
    # The definitions say so, instead of calling the columns continuous.
    from pathlib import Path

    readme = Path(__file__).resolve().parents[1].joinpath("README.md").read_text()
    for text in (module.__doc__, readme):
        flat = " ".join(text.split())
        assert "equally distant from j 2 pi resonance_hz" in flat
        assert "It is continuous across a population" not in flat and "it is continuous across a population" not in flat
