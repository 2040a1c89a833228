"""The report of one response's analysis (``doe analyze``): model text, every table, the figures.

Built on :class:`doe.reporting.report.Report`; tables come from
:class:`doe.analysis.Analysis`.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from . import plots
from ..analysis.analyze import Analysis
from ..errors import DoeInputError
from ..io import folder_writer
from .report import Report

#: Factors above which the report leaves out the interaction plot matrix (k x k panels).
MAX_INTERACTION_FACTORS = 6

TABLE_CAPTIONS = {
    "coefficients": "Coded coefficients (factors coded -1..+1; Effect = 2 x Coef for two-level terms)",
    "anova": "Analysis of variance (adjusted SS; Contribution = sequential SS / total SS)",
    "summary": "Model summary (percent; R-sq(pred) from PRESS)",
    "effects": "Effect sizes and % contribution, largest first",
    "factors": "Factor letters and their coding",
    "equation": "Regression equation in uncoded units",
    "lenth": "Lenth's pseudo standard error (no error degrees of freedom)",
    "stationary": "Stationary point of the fitted surface (natural units)",
    "canonical": "Canonical analysis: eigenvalues and axes (coded units)",
    "elimination": "Model selection (backward elimination or stepwise), step by step",
    "diagnostics": "Fits and diagnostics of every run (standardized and deleted residuals, leverage, Cook's "
                   "distance, DFITS)",
    "unusual": "Unusual observations (R: |standardized residual| > 2; X: leverage above min(3p/n, 0.99))",
    "aliases": "Alias structure (letters; the factor key is in factors.csv)",
    "boxcox": "Box-Cox transformation: the lambda used, the estimate and its 95% interval",
}


def analysis_report(analysis: Analysis, title: str | None = None, manifest: dict | None = None,
                    presets: str | None = None, figures: bool = True, printouts=()) -> Report:
    """A :class:`Report` of one response's analysis: model text, every table, and the figures.

    Without pure error (simulated runs, or no replicates) the report leads
    with the effect sizes and % contribution; otherwise with the ANOVA.
    ``printouts``: ``(heading, session text)`` pages after the model (the
    Response Optimization), printed monospaced as the session prints them.
    """
    fit = analysis.fit
    report = Report(title or f"Analysis of {fit.response}", manifest, presets)
    report.add_text("Model", model_text(analysis))
    for heading, text in printouts:
        report.add_text(heading, text, mono=True)
    tables = analysis.tables()
    order = list(tables)
    if not fit.has_pure_error:
        order.insert(0, order.pop(order.index("effects")))
    for name in order:
        report.add_table(name, tables[name], TABLE_CAPTIONS[name])
    if figures:
        for figure, caption in analysis_figures(analysis):
            report.add_figure(figure, caption)
        for figure, caption, name in design_figures(analysis):  # last: the other figures keep their numbers
            report.add_figure(figure, caption, name=name)
    return report


def write_analysis_report(analysis: Analysis, out_dir, *, title: str | None = None, manifest: dict | None = None,
                          presets: str | None = None, figures: bool = True,
                          links: dict[str, str] | None = None, printouts=()) -> dict[str, Path]:
    """Write one response's analysis into ``out_dir`` (a path or a :class:`doe.io.FolderWriter`): the
    tables as CSV, ``equation.txt``, ``report.pdf``; ``links`` (``{href: label}``) go on its ``index.html``.

    The notes of the fit (among them the P-value note when there is no pure
    error) go under every table of the PDF that prints P-values, into
    ``equation.txt``, and into ``notes.txt`` beside the CSVs.

    Returns
    -------
    dict
        ``{"report": ..., "coefficients": ..., "anova": ..., "summary": ..., "equation_text": ...,
        "notes": ... (when there are notes), ...}``.
    """
    report = analysis_report(analysis, title, manifest, presets, figures, printouts)
    writer = folder_writer(out_dir)
    paths = report.write(writer, links=links)
    paths["equation_text"] = writer.write_text("equation.txt", equation_text(analysis))
    if analysis.notes:
        paths["notes"] = writer.write_text("notes.txt", "\n\n".join(analysis.notes) + "\n")
    return paths


def model_text(analysis: Analysis) -> str:
    """The model in words: response, terms, factor letters, runs, the equation, and the notes."""
    fit = analysis.fit
    pure_df = fit.pure_error[1]
    repeats = " (simulated: repeated runs are identical, so no pure error)" if fit.simulated and pure_df else ""
    paragraphs = [
        f"Response: {fit.response}. Model: {analysis.model or 'as given'}; terms: "
        f"{', '.join(fit.label(term) for term in fit.terms)}{', Ct Pt' if fit.curvature else ''}"
        f"{', Blocks' if fit.blocks else ''} (and the constant).",
        "Factors: " + "; ".join(_describe_factor(factor) for factor in fit.factors) + ".",
        f"Runs: {fit.n_runs}; error degrees of freedom {fit.df_error}; replicate degrees of freedom "
        f"{pure_df}{repeats}.",
        "Regression equation in uncoded units:",
        *analysis.equation.text.splitlines(),
    ]
    if not fit.has_pure_error:
        paragraphs.append("Without pure error, read the effect sizes and % contribution first; the P-values "
                          "are printed with a note.")
    paragraphs += [f"Note: {note}" for note in analysis.notes]
    return "\n\n".join(paragraphs)


def equation_text(analysis: Analysis) -> str:
    """The contents of ``equation.txt``: the uncoded equation, the factor letters, and the notes."""
    fit = analysis.fit
    lines = [f"Regression equation in uncoded units ({fit.response})", "", analysis.equation.text, "",
             "Factors (letters name the terms of the effects charts and the alias table):"]
    lines += [f"  {_describe_factor(factor)}" for factor in fit.factors]
    lines += [""] + [f"Note: {note}" for note in analysis.notes]
    return "\n".join(lines).rstrip() + "\n"


def analysis_figures(analysis: Analysis) -> list[tuple[Figure, str]]:
    """The figures of an analysis report, each with its caption."""
    fit, alpha = analysis.fit, analysis.alpha
    figures = []
    try:
        figures += [(plots.pareto_chart(fit, alpha), "Pareto chart of the effects"),
                    (plots.normal_effects_plot(fit, alpha), "Normal plot of the effects"),
                    (plots.half_normal_effects_plot(fit, alpha), "Half-normal plot of the effects")]
    except DoeInputError:
        pass  # no error DF and too few two-level effects for Lenth's PSE: nothing to judge effects by
    names = [factor.name for factor in fit.factors]
    figures.append((plots.main_effects_plot(fit.data, fit.response, names), "Main effects (data means)"))
    if 2 <= len(names) <= MAX_INTERACTION_FACTORS:
        # Continuous factors at more than three levels (axial points, space-filling designs): fitted means,
        # each traced at its low, centre and high setting.
        many = any(not f.categorical and fit.data[f.name].nunique() > 3 for f in fit.factors)
        figures.append((plots.interaction_plot_matrix(fit.data, fit.response, names, fit=fit if many else None),
                        "Interaction plot matrix (fitted means; continuous factors at low, centre and high)" if many
                        else "Interaction plot matrix (data means)"))
    if fit.df_error > 0:
        figures.append((plots.residual_plots(fit), "Residual plots"))
    continuous = [factor for factor in fit.factors if not factor.categorical]
    if len(continuous) >= 2:
        terms = {fit.label(term): term for term in fit.terms}
        weight = dict.fromkeys((f.letter for f in continuous), 0.0)
        for row in analysis.effects.itertuples(index=False):
            for letter in terms[row.Term].letters if row.Term in terms else ():
                if letter in weight:
                    weight[letter] += row.Contribution
        x, y = sorted(continuous, key=lambda f: -weight[f.letter])[:2]
        figures.append((plots.contour_plot(fit, x.name, y.name),
                        "Contour plot over the two factors with the largest contributions; others held at "
                        "their centre (categorical factors at their first level)"))
        figures.append((plots.surface_plot(fit, x.name, y.name), "Surface plot of the same"))
    return figures


def design_figures(analysis: Analysis) -> list[tuple[Figure, str, str]]:
    """The design the model was fitted on, after the analysis figures: a pair plot of the runs (up to
    :data:`MAX_INTERACTION_FACTORS` factors) and the correlations of the factor columns; continuous design
    factors only (not categorical factors, not covariates), and only when there are two or more."""
    fit = analysis.fit
    names = [f.name for f in fit.factors if not f.categorical and f.name not in fit.covariates]
    if len(names) < 2:
        return []
    figures = []
    if len(names) <= MAX_INTERACTION_FACTORS:
        figures.append((plots.design_pair_plot(fit.data, names), "Design: the runs in each pair of factors "
                        "(natural units; a histogram of each factor's settings on the diagonal)",
                        "figure-design-pairs"))
    figures.append((plots.design_correlation_map(fit.data, names), "Design: correlations r between the factor "
                    "columns (0 off the diagonal: orthogonal columns)", "figure-design-correlations"))
    return figures


def _describe_factor(factor) -> str:
    if factor.categorical:
        return f"{factor.letter} = {factor.name} (categorical: {', '.join(map(str, factor.levels))})"
    return f"{factor.letter} = {factor.name} (coded -1 at {factor.low:g}, +1 at {factor.high:g})"
