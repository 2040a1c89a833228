"""One response analysed end to end: fit, optional Box-Cox, reduction or stepwise, and every Minitab table."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import pandas as pd

from ..errors import DoeInputError
from ..limits import SIGNIFICANCE
from .aliases import alias_chains, is_fractional
from .anova import anova_table, coefficient_table, model_summary
from .boxcox import BoxCoxResult, choose_lambda
from .data import factor_coding, spec_context
from .diagnostics import diagnostics_table, unusual_observations
from .effects import LenthResult, effect_sizes, lenth_pse
from .equation import Equation, uncoded_equation
from .factors import factor_table
from .model import FittedModel, fit_model
from .prediction import prediction_table
from .reduce import backward_elimination
from .session import BLANK_WHEN_MISSING, render_table, session_html, session_text
from .stepwise import DEFAULT_ALPHA, stepwise as stepwise_selection
from .surface import CanonicalAnalysis, canonical_analysis, canonical_skip_reason


@dataclass(frozen=True)
class Analysis:
    """Every table of one response's analysis.

    Attributes
    ----------
    fit : FittedModel
        The final model (after Box-Cox, reduction or stepwise, when asked).
    coefficients, anova, model_summary : DataFrame
        See :mod:`doe.analysis.anova` (``model_summary``: S, R-sq, R-sq(adj),
        R-sq(pred); :meth:`summary` is the whole session as text).
    equation : Equation
        Regression equation in uncoded units.
    factors : DataFrame
        Letter -> factor mapping with codings.
    effects : DataFrame
        Terms by % contribution, largest first.
    lenth : LenthResult or None
        Lenth's PSE, when the error has no degrees of freedom.
    canonical : CanonicalAnalysis or None
        Stationary point and eigenvalues, for second-order models.
    elimination : DataFrame or None
        Backward-elimination or stepwise steps, when asked.
    model : str
        The model as given.
    alpha : float
        Significance level of the plots, Lenth's ME and the intervals.
    diagnostics, unusual : DataFrame
        Fits and diagnostics of every run; the unusual ones (R, X flags).
    aliases : DataFrame or None
        Alias chains, for a fractional two-level design.
    boxcox : BoxCoxResult or None
        The Box-Cox lambda, when asked.
    canonical_note : str or None
        Why the canonical analysis was skipped.
    model_notes : tuple of str
        What the caller changed of the model or the data as given (``doe analyze``: a quadratic fitted with
        Ct Pt in place of inseparable squares, a numeric-looking factor read as text), printed first.
    """

    fit: FittedModel
    coefficients: pd.DataFrame
    anova: pd.DataFrame
    model_summary: pd.DataFrame
    equation: Equation
    factors: pd.DataFrame
    effects: pd.DataFrame
    lenth: LenthResult | None
    canonical: CanonicalAnalysis | None
    elimination: pd.DataFrame | None
    model: str
    alpha: float = 0.05
    diagnostics: pd.DataFrame = field(default_factory=pd.DataFrame, repr=False)
    unusual: pd.DataFrame = field(default_factory=pd.DataFrame, repr=False)
    aliases: pd.DataFrame | None = None
    boxcox: BoxCoxResult | None = None
    canonical_note: str | None = None
    model_notes: tuple[str, ...] = ()

    @property
    def response(self) -> str:
        """The analysed response column."""
        return self.fit.response

    @property
    def notes(self) -> tuple[str, ...]:
        """The fit's notes (aliased terms, blocks, omitted runs, the P-value note) and the analysis's own."""
        notes = list(self.model_notes) + list(self.fit.notes)
        if self.boxcox is not None:
            notes.insert(0, f"Box-Cox transformation: the model is fitted to {self.boxcox.transform_text} "
                            f"(lambda {self.boxcox.used:g}, {self.boxcox.chosen}; estimate "
                            f"{self.boxcox.estimate:.4g}); predictions are back-transformed to {self.response}.")
        if self.canonical_note:
            notes.append(f"No canonical analysis: {self.canonical_note}.")
        if self.canonical is not None and self.canonical.kind.startswith("ridge"):
            notes.append(f"Canonical analysis: {self.canonical.kind}.")
        return tuple(notes)

    def tables(self) -> dict[str, pd.DataFrame]:
        """Every table by its file name (without ``.csv``), in report order."""
        tables = {"anova": self.anova, "summary": self.model_summary, "coefficients": self.coefficients,
                  "equation": self.equation.table, "effects": self.effects, "factors": self.factors,
                  "diagnostics": self.diagnostics, "unusual": self.unusual}
        if self.lenth is not None:
            tables["lenth"] = self.lenth.table()
        if self.canonical is not None:
            tables["stationary"] = self.canonical.stationary
            tables["canonical"] = self.canonical.eigen
        if self.elimination is not None:
            tables["elimination"] = self.elimination
        if self.aliases is not None:
            tables["aliases"] = self.aliases
        if self.boxcox is not None:
            tables["boxcox"] = self.boxcox.table()
        return tables

    def predict(self, frame: pd.DataFrame, interval: str = "both", alpha: float | None = None) -> pd.DataFrame:
        """Fit, SE Fit, confidence and/or prediction interval at the settings of ``frame``
        (:func:`doe.analysis.prediction.prediction_table`; ``alpha`` defaults to the analysis's)."""
        return prediction_table(self.fit, frame, interval, self.alpha if alpha is None else alpha)

    def sections(self) -> dict[str, object]:
        """The session's sections, in Minitab's order (tables and text)."""
        sections = {}
        if "Coding" in self.factors.columns:
            blank = [c for c in ("Levels",) if not self.factors[c].astype(str).str.strip().any()]
            sections["Factor Information"] = self.factors.drop(columns=blank)
        if self.boxcox is not None:
            sections["Box-Cox Transformation"] = self.boxcox.table()
        sections["Coded Coefficients"] = self.coefficients
        sections["Model Summary"] = self.model_summary
        sections["Analysis of Variance"] = self.anova
        sections["Regression Equation in Uncoded Units"] = self.equation.text
        if self.lenth is not None:
            sections["Lenth's Pseudo Standard Error"] = self.lenth.table()
        if self.elimination is not None and len(self.elimination):
            sections["Model Selection Steps"] = self.elimination
        if self.canonical is not None:
            sections["Stationary Point"] = self.canonical.stationary
            sections["Canonical Analysis (coded units)"] = self.canonical.eigen
        if self.aliases is not None:
            key = ", ".join(f"{letter} = {name}" for letter, name in self.aliases.attrs.get("key", {}).items())
            sections["Alias Structure"] = render_table(self.aliases) + f"\n\nFactor key: {key}"
        if len(self.unusual):
            sections["Fits and Diagnostics for Unusual Observations"] = (
                render_table(self.unusual) + "\n\nR  Large residual    X  Unusual X")
        return sections

    @property
    def heading(self) -> str:
        factors = ", ".join(f.name for f in self.fit.factors)
        return f"Regression Analysis: {self.response} versus {factors}"

    def summary(self) -> str:
        """The session text, as Minitab's session window shows the analysis (what ``doe analyze`` prints)."""
        sections = self.sections()
        if self.fit.df_error == 0:  # Minitab prints * where a saturated model has no standard error
            blank = BLANK_WHEN_MISSING - {"SE Coef", "T-Value", "P-Value"}
            sections["Coded Coefficients"] = render_table(self.coefficients, blank)
        return session_text(sections, self.heading, self.notes)

    def _repr_html_(self) -> str:
        return session_html(self.sections(), self.heading, self.notes)

    def __repr__(self) -> str:
        row = self.model_summary.iloc[0]
        r_sq = f"{row['R-sq']:.2f}%" if pd.notna(row["R-sq"]) else "*"
        return (f"<Analysis of {self.response!r}: model {self.model or 'as given'!r}, {self.fit.n_runs} runs, "
                f"{len(self.fit.terms)} terms, R-sq {r_sq}; print(.summary()) shows the session, "
                f".tables() gives every table>")

    __str__ = summary


def summarize(fit: FittedModel, *, model: str = "", alpha: float = 0.05, elimination: pd.DataFrame | None = None,
              boxcox: BoxCoxResult | None = None, coding: Mapping[str, str] | None = None) -> Analysis:
    """All tables of an already fitted model (``model`` describes it; ``alpha`` as for :func:`analyze`)."""
    alpha = SIGNIFICANCE.check(alpha, "alpha")
    coefficients = coefficient_table(fit)
    two_level = coefficients["Effect"].dropna()
    lenth = lenth_pse(two_level, alpha) if fit.df_error == 0 and len(two_level) >= 2 else None
    canonical, canonical_note = None, None
    if any(term.is_square for term in fit.terms) or any(term.is_square for term in fit.aliased):
        canonical_note = canonical_skip_reason(fit)
        canonical = canonical_analysis(fit) if canonical_note is None else None
    factors = factor_table(fit.factors)
    if coding:
        factors["Coding"] = [coding.get(name, "") for name in factors["Factor"]]
    diagnostics = diagnostics_table(fit)
    aliases = alias_chains(fit) if is_fractional(fit) else None
    return Analysis(fit, coefficients, anova_table(fit), model_summary(fit), uncoded_equation(fit), factors,
                    effect_sizes(fit), lenth, canonical, elimination, model, alpha, diagnostics,
                    unusual_observations(fit, diagnostics), aliases, boxcox, canonical_note)


def factor_arguments(factors, ranges=None) -> tuple[list[str], dict]:
    """(names, ranges) from the natural ways of naming factors in Python: names (``["body_mass", ...]``),
    ``"NAME=LOW:HIGH"`` texts, or a mapping ``{"body_mass": (45, 85)}`` (None for a factor coded by the
    data); ``ranges`` given beside them win."""
    names, found = [], {}
    if isinstance(factors, str):
        factors = [part.strip() for part in factors.split(",") if part.strip()]
    items = factors.items() if isinstance(factors, Mapping) else ((f, None) for f in factors)
    for name, limits in items:
        name = str(name).strip()
        if limits is None and "=" in name:
            name, _, spec = name.partition("=")
            name, limits = name.strip(), spec.split(":")
        if limits is not None:
            try:
                low, high = (float(v) for v in limits)
            except (TypeError, ValueError):
                raise DoeInputError(f"factor {name}: range {limits!r} is not (low, high) in natural units") from None
            found[name] = (low, high)
        names.append(name)
    return names, {**found, **dict(ranges or {})}


def analyze(frame: pd.DataFrame, response: str, factors: Sequence[str], model: str = "quadratic", *,
            ranges: Mapping[str, tuple] | None = None, categorical: Sequence[str] = (),
            levels: Mapping[str, Sequence] | None = None, reduce: float | None = None, alpha: float = 0.05,
            curvature: bool | None = None, simulated: bool = False, blocks: str | None = "auto",
            covariates: Sequence[str] = (), letters: bool = False, boxcox: str | float | None = None,
            stepwise: str | None = None, alpha_enter: float = DEFAULT_ALPHA,
            alpha_remove: float = DEFAULT_ALPHA, force: Sequence[str] = (),
            coding: Mapping[str, str] | None = None) -> Analysis:
    """Fit ``model`` to ``response``, optionally transform, reduce or select it, and compute every table.

    Parameters
    ----------
    frame, response, factors, model, ranges, categorical, levels, curvature, simulated, blocks, covariates, letters
        As for :func:`doe.analysis.model.fit_model`.
    reduce : float, optional
        Alpha to remove for hierarchical backward elimination.
    alpha : float
        Significance level of the effects plots, Lenth's ME and the intervals.
    boxcox : "auto" or float, optional
        Box-Cox transform the response (:mod:`doe.analysis.boxcox`).
    stepwise : {"forward", "both"}, optional
        Stepwise selection among the model's terms (:mod:`doe.analysis.stepwise`),
        with ``alpha_enter``, ``alpha_remove`` and the ``force``\\ d terms.
    coding : mapping, optional
        ``{factor: where its coding came from}``, shown in the factor table. Without it (a Python call)
        each factor is coded as ``doe analyze`` codes it (:func:`doe.analysis.data.factor_coding`): by the
        design specification in ``frame.attrs["design_spec"]``, the worksheet's ``<factor>_coded``
        columns, then ``ranges`` / ``levels``, else the data's minimum and maximum; so a table read
        back from ``runs.csv`` gives the command line's coefficients.

    Returns
    -------
    Analysis
    """
    if reduce is not None and stepwise is not None:
        raise DoeInputError("choose either backward elimination (--reduce) or stepwise selection, not both")
    factors, ranges = factor_arguments(factors, ranges)
    if coding is None:  # a Python call: the coding rule of `doe analyze` (doe.analysis.data.factor_coding)
        ranges, levels, coding = factor_coding(frame, factors, spec_context(frame.attrs.get("design_spec")),
                                               ranges=ranges, levels=levels)
    fit = fit_model(frame, response, factors, model, ranges=ranges, categorical=categorical, levels=levels,
                    curvature=curvature, simulated=simulated, blocks=blocks, covariates=covariates,
                    letters=letters)
    transform = None
    if boxcox is not None:
        transform = choose_lambda(fit, boxcox)
        fit = fit.with_boxcox(transform.used)
    elimination = None
    if reduce is not None:
        fit, elimination = backward_elimination(fit, reduce)
    elif stepwise is not None:
        fit, elimination = stepwise_selection(fit, stepwise, alpha_enter, alpha_remove, force)
    elif force:
        raise DoeInputError("terms to include in every model (--include-terms) apply to stepwise selection; add "
                            "--stepwise forward|both")
    return summarize(fit, model=model, alpha=alpha, elimination=elimination, boxcox=transform, coding=coding)
