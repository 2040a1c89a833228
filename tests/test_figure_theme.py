"""One theme for every figure (seaborn's whitegrid / paper / deep, through matplotlib.rc_context), seaborn's
artists where it draws (histograms, pair plot, heat maps), and figures that are the same bytes when redrawn."""

import itertools

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
import seaborn as sns
from matplotlib.colors import to_rgba

from doe.analysis import fit_model
from doe.analysis.robust import main_effects_figure
from doe.io import write_figure
from doe.model.body import body_models
from doe.reporting import plots
from doe.reporting.plots._common import THEME_FONT
from doe.reporting.plots.evaluation import correlation_map, fds_plot
from doe.reporting.plots.residuals import residual_bins
from doe.validation.targets import load_target
from doe.validation.validate import target_frame, validation_curves

from test_plots import one_dof_table

NOT_FIGURES = {"QUANTITIES", "response_grid", "figure_theme"}


@pytest.fixture(scope="module")
def factorial():
    """A replicated 2^3 with noise (seeded): a fit with error degrees of freedom."""
    rng = np.random.default_rng(7)
    frame = pd.DataFrame([levels for levels in itertools.product((-1, 1), repeat=3) for _ in range(2)],
                         columns=["mass", "k4", "damping"])
    frame["peak"] = 5 + 2 * frame["mass"] - frame["k4"] + rng.normal(0, 0.2, len(frame))
    return frame


@pytest.fixture(scope="module")
def space_filling():
    """30 runs of three factors, correlated on purpose (k4 follows mass): a heat map with something to show."""
    rng = np.random.default_rng(3)
    mass = rng.uniform(50, 90, 30)
    frame = pd.DataFrame({"mass": mass, "k4": 0.5 + (mass - 50) / 40 + rng.normal(0, 0.2, 30),
                          "damping": rng.uniform(0.5, 1.5, 30)})
    frame["peak"] = 1 + 0.02 * frame["mass"] - (frame["k4"] - 1) ** 2 + rng.normal(0, 0.05, 30)
    return frame


def figure_makers(factorial, space_filling):
    """name -> a function drawing that figure: every public figure function of doe.reporting.plots, and the
    figures made elsewhere (design evaluation, Taguchi main effects)."""
    fit = fit_model(factorial, "peak", ["mass", "k4", "damping"], "2fi")
    surface = fit_model(space_filling, "peak", ["mass", "k4", "damping"], "quadratic")
    freq = np.linspace(0.5, 20, 60)
    t = np.arange(400) / 100.0
    sobol = pd.DataFrame({"metric": "peak", "factor": ["mass", "k4"], "S1": [0.6, 0.3], "S1_conf": [0.05, 0.04],
                          "ST": [0.65, 0.35], "ST_conf": [0.05, 0.04]})
    convergence = pd.concat([sobol.assign(n=n) for n in (64, 128, 256)], ignore_index=True)
    residuals = pd.DataFrame({"subject": "s1", "quantity": "stht", "part": "mag", "freq_hz": freq,
                              "before": np.sin(freq), "after": 0.1 * np.sin(freq)})
    model = body_models()
    summary = pd.DataFrame({"A": [1, 1, 2, 2], "B": [1, 2, 1, 2], "y_mean": [3.0, 4.0, 5.0, 7.0],
                            "y_sn": [9.0, 10.0, 12.0, 15.0]})
    correlations = pd.DataFrame(np.abs(np.corrcoef(space_filling.to_numpy(), rowvar=False)),
                                columns=list(space_filling.columns)).assign(Term=list(space_filling.columns))
    correlations = correlations[["Term", *space_filling.columns]]
    return {
        "pareto_chart": lambda: plots.pareto_chart(fit),
        "normal_effects_plot": lambda: plots.normal_effects_plot(fit),
        "half_normal_effects_plot": lambda: plots.half_normal_effects_plot(fit),
        "main_effects_plot": lambda: plots.main_effects_plot(factorial, "peak", ["mass", "k4", "damping"]),
        "interaction_plot_matrix": lambda: plots.interaction_plot_matrix(factorial, "peak", ["mass", "k4"]),
        "residual_plots": lambda: plots.residual_plots(fit),
        "contour_plot": lambda: plots.contour_plot(surface, "mass", "k4"),
        "surface_plot": lambda: plots.surface_plot(surface, "mass", "k4"),
        "parity_plot": lambda: plots.parity_plot(surface),
        "response_curves": lambda: plots.response_curves(one_dof_table([50.0, 80.0])),
        "sensitivity_figure": lambda: plots.sensitivity_figure(sobol),
        "sobol_convergence_figure": lambda: plots.sobol_convergence_figure(convergence),
        "population_histograms": lambda: plots.population_histograms(space_filling, bins=12),
        "exposure_figure": lambda: plots.exposure_figure(100.0, {"floor": np.sin(7 * t)}, {"floor": np.ones(301)},
                                                         {"floor": 0.7}, {"floor": 1.0}),
        "seat_transmissibility_figure": lambda: plots.seat_transmissibility_figure(
            freq, {"seat": 1 / np.sqrt((1 - (freq / 4) ** 2) ** 2 + (0.6 * freq / 4) ** 2)}, floor_weighted_psd=freq),
        "validation_figure": lambda: plots.validation_figure({"paper": validation_curves(model)},
                                                             target_frame(load_target()), "ISO 5982", (4.0, 6.0)),
        "calibration_figure": lambda: plots.calibration_figure(residuals),
        "design_pair_plot": lambda: plots.design_pair_plot(space_filling, ["mass", "k4", "damping"]),
        "design_correlation_map": lambda: plots.design_correlation_map(space_filling, ["mass", "k4", "damping"]),
        "correlation_map": lambda: correlation_map(correlations),
        "fds_plot": lambda: fds_plot({"design": pd.DataFrame({"Fraction": [0.0, 0.5, 1.0], "SPV": [1, 2, 4]})}),
        "main_effects_figure": lambda: main_effects_figure(summary, ["A", "B"], "y", "larger"),
    }


def test_every_figure_is_drawn_in_the_theme_and_leaves_global_state_alone(factorial, space_filling, tmp_path):
    makers = figure_makers(factorial, space_filling)
    assert set(plots.__all__) - NOT_FIGURES <= set(makers)  # a new figure function needs a case here
    before = dict(matplotlib.rcParams)
    theme = plots.figure_theme()
    assert theme["font.family"] == [THEME_FONT] and theme["axes.grid"] is True  # seaborn's whitegrid
    assert theme["axes.edgecolor"] == sns.axes_style("whitegrid")["axes.edgecolor"] == ".8"
    for name, make in makers.items():
        figure = make()
        write_figure(tmp_path / f"{name}.png", figure, dpi=40)  # drawn outside the theme, as reports save them
        for ax in figure.axes:
            ticks = ax.xaxis.get_major_ticks() + ax.yaxis.get_major_ticks()
            assert ticks, (name, ax)
            for tick in ticks:  # the last ticks too: made at draw time, they copy the first
                assert tick.label1.get_fontfamily() == [THEME_FONT], (name, ax.get_title())
                assert to_rgba(tick.gridline.get_color()) == to_rgba(theme["grid.color"]), name
            if ax.name != "3d":
                assert to_rgba(ax.spines["left"].get_edgecolor()) == to_rgba(".8"), name
        for text in figure.texts:
            assert text.get_fontfamily() == [THEME_FONT], (name, text.get_text())
    assert dict(matplotlib.rcParams) == before  # nothing set globally (no sns.set_theme)
    assert plt.get_fignums() == []  # the pair plot's pyplot figure is closed: pyplot holds no figure


def test_matplotlib_outside_the_figures_keeps_its_defaults():
    figure = matplotlib.figure.Figure()
    ax = figure.add_subplot()
    assert ax.xaxis.get_major_ticks()[0].label1.get_fontfamily() == matplotlib.rcParams["font.family"]
    assert not ax.xaxis.get_major_ticks()[0].gridline.get_visible()  # matplotlib's default: no grid


def test_residual_histogram_is_seaborns_with_numpys_bins(factorial):
    fit = fit_model(factorial, "peak", ["mass", "k4", "damping"], "2fi")
    figure = plots.residual_plots(fit)
    assert [ax.get_title() for ax in figure.axes] == ["Normal Probability Plot", "Versus Fits", "Histogram",
                                                     "Versus Order"]
    histogram = figure.axes[2]
    residuals = np.asarray(fit.results.resid, dtype=float)
    counts, edges = np.histogram(residuals, bins=residual_bins(len(residuals)))  # independent computation
    bars = sorted(histogram.patches, key=lambda patch: patch.get_x())
    assert len(bars) == len(counts) == 5  # 16 runs: int(sqrt(16)) + 1 = 5 bins
    assert [bar.get_height() for bar in bars] == list(counts)
    np.testing.assert_allclose([bar.get_x() for bar in bars], edges[:-1], rtol=0, atol=1e-12)
    assert histogram.get_xlabel() == "Residual" and histogram.get_ylabel() == "Frequency"


def test_population_histograms_are_seaborns_with_numpys_bins(space_filling):
    frame = space_filling.assign(mass=space_filling["mass"].where(space_filling.index != 4))  # one NaN: left out
    figure = plots.population_histograms(frame, columns=["mass", "damping"], bins=12)
    for ax, column in zip(figure.axes, ["mass", "damping"]):
        values = frame[column].to_numpy(dtype=float)
        counts, edges = np.histogram(values[np.isfinite(values)], bins=12)
        bars = sorted(ax.patches, key=lambda patch: patch.get_x())
        assert len(bars) == 12 and [bar.get_height() for bar in bars] == list(counts), column
        np.testing.assert_allclose([bars[0].get_x(), bars[-1].get_x() + bars[-1].get_width()],
                                   [edges[0], edges[-1]], rtol=1e-12)
    assert sum(bar.get_height() for bar in figure.axes[0].patches) == 29


def test_design_heat_map_prints_numpys_correlations(space_filling):
    factors = ["mass", "k4", "damping"]
    figure = plots.design_correlation_map(space_filling, factors)
    ax = figure.axes[0]
    expected = np.corrcoef(space_filling[factors].to_numpy(), rowvar=False)  # independent computation
    printed = np.array([float(text.get_text()) for text in ax.texts]).reshape(3, 3)  # row by row
    np.testing.assert_allclose(printed, expected, atol=0.005 + 1e-12)
    assert printed[0, 1] > 0.5  # k4 follows mass in this design
    assert [label.get_text() for label in ax.get_yticklabels()] == factors
    assert len(figure.axes) == 2 and figure.axes[1].get_ylabel() == "r"  # the heat map and its colour bar


def test_orthogonal_design_prints_zeros_not_minus_zeros():
    design = pd.DataFrame(list(itertools.product((-1.0, 1.0), repeat=3)), columns=["a", "b", "c"])
    texts = [t.get_text() for t in plots.design_correlation_map(design, ["a", "b", "c"]).axes[0].texts]
    assert texts == ["1.00", "0.00", "0.00", "0.00", "1.00", "0.00", "0.00", "0.00", "1.00"]


def test_design_pair_plot_shows_every_run_in_every_pair(space_filling):
    factors = ["mass", "k4", "damping"]
    figure = plots.design_pair_plot(space_filling, factors)
    scatter = [ax for ax in figure.axes if ax.collections]
    assert len(scatter) == 3  # the lower triangle of 3 factors: (k4, mass), (damping, mass), (damping, k4)
    for ax in scatter:
        x, y = ax.get_xlabel() or None, ax.get_ylabel() or None
        assert len(ax.collections[0].get_offsets()) == len(space_filling), (x, y)
    pairs = {tuple(np.round(ax.collections[0].get_offsets()[0], 9)) for ax in scatter}
    first = space_filling.iloc[0]
    assert pairs == {tuple(np.round([first[a], first[b]], 9)) for a, b in
                     [("mass", "k4"), ("mass", "damping"), ("k4", "damping")]}


def test_a_figure_drawn_twice_is_the_same_png_bytes(space_filling, tmp_path):
    for name, make in [("pairs", lambda: plots.design_pair_plot(space_filling, ["mass", "k4"])),
                       ("histograms", lambda: plots.population_histograms(space_filling, bins=10)),
                       ("map", lambda: plots.design_correlation_map(space_filling, ["mass", "k4", "damping"]))]:
        first = write_figure(tmp_path / f"{name}-1.png", make(), dpi=50).read_bytes()
        second = write_figure(tmp_path / f"{name}-2.png", make(), dpi=50).read_bytes()
        assert first == second, name

