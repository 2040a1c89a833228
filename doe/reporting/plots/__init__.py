"""Figures, one function per kind; each returns a matplotlib Figure on the Agg canvas (never shown).

Effects: :func:`pareto_chart`, :func:`normal_effects_plot`,
:func:`half_normal_effects_plot`. Data means: :func:`main_effects_plot`,
:func:`interaction_plot_matrix`. Diagnostics: :func:`residual_plots`. Fitted
surfaces: :func:`contour_plot`, :func:`surface_plot`, :func:`parity_plot`. Frequency responses:
:func:`response_curves` (the paper's Figures 5-11). Studies beyond the paper:
:func:`sensitivity_figure` (Sobol / Morris indices), :func:`sobol_convergence_figure`, :func:`population_histograms`. Exposure:
:func:`exposure_figure` (weighted acceleration and running r.m.s. of a record),
:func:`seat_transmissibility_figure`. The model against people: :func:`validation_figure`, :func:`calibration_figure`.
Designs: :func:`design_pair_plot`, :func:`design_correlation_map`.

Every figure is drawn under one theme, :func:`figure_theme` (seaborn's whitegrid style, paper context and deep
palette, applied with ``matplotlib.rc_context`` so that ``import doe`` changes no global matplotlib state);
seaborn draws the statistical figures (histograms, pair plot, heat maps), matplotlib the rest.
"""

from ._common import figure_theme
from .curves import QUANTITIES, response_curves
from .design import design_correlation_map, design_pair_plot
from .exposure import exposure_figure, seat_transmissibility_figure
from .effects import half_normal_effects_plot, normal_effects_plot, pareto_chart
from .factorial import interaction_plot_matrix, main_effects_plot
from .population import population_histograms
from .residuals import residual_plots
from .sensitivity import sensitivity_figure, sobol_convergence_figure
from .surface import contour_plot, parity_plot, response_grid, surface_plot
from .validation import calibration_figure, validation_figure

__all__ = [
    "QUANTITIES", "contour_plot", "design_correlation_map", "design_pair_plot", "figure_theme", "exposure_figure", "half_normal_effects_plot", "interaction_plot_matrix", "main_effects_plot",
    "normal_effects_plot", "parity_plot", "pareto_chart", "population_histograms", "residual_plots", "response_curves",
    "response_grid", "seat_transmissibility_figure", "sensitivity_figure", "sobol_convergence_figure", "surface_plot",
    "calibration_figure", "validation_figure",
]
