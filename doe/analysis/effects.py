"""Effects: their sizes, Lenth's pseudo standard error, and what the effects plots show.

Minitab judges effects two ways. With error degrees of freedom, it plots
standardized effects (t-values) against the t critical value. A saturated
two-level design has none, and Minitab plots the effects themselves against
the margin of error of Lenth's pseudo standard error (PSE)::

    s0  = 1.5 * median |c_j|
    PSE = 1.5 * median { |c_j| : |c_j| < 2.5 s0 }
    ME  = t(1 - alpha/2; m/3) * PSE
    SME = t(gamma; m/3) * PSE,   gamma = (1 + (1 - alpha)^(1/m)) / 2

for the m effects c_j ("Quick and easy analysis of unreplicated factorials",
Technometrics 31(4), 1989).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from ..errors import DoeInputError
from ..limits import SIGNIFICANCE
from .anova import coefficient_table, term_tests
from .model import FittedModel


@dataclass(frozen=True)
class LenthResult:
    """Lenth's PSE with its margin of error (ME) and simultaneous margin of error (SME)."""

    pse: float
    me: float
    sme: float
    df: float
    alpha: float
    n_effects: int

    def table(self) -> pd.DataFrame:
        """One row: ``PSE, ME, SME, DF, Alpha, Effects``."""
        return pd.DataFrame([[self.pse, self.me, self.sme, self.df, self.alpha, self.n_effects]],
                            columns=["PSE", "ME", "SME", "DF", "Alpha", "Effects"])


def lenth_pse(effects, alpha: float = 0.05) -> LenthResult:
    """Lenth's pseudo standard error of unreplicated two-level effects.

    Parameters
    ----------
    effects : array_like
        The m effect estimates (contrasts), e.g. the 15 effects of a 2^4.
    alpha : float
        Significance level of ME and SME.

    Returns
    -------
    LenthResult
    """
    values = np.abs(np.asarray(effects, dtype=float))
    if values.size < 2 or not np.isfinite(values).all():
        raise DoeInputError("Lenth's PSE needs at least two finite effects")
    alpha = SIGNIFICANCE.check(alpha, "alpha")
    s0 = 1.5 * np.median(values)
    trimmed = values[values < 2.5 * s0]
    pse = 1.5 * np.median(trimmed) if trimmed.size else s0
    m = values.size
    df = m / 3.0
    gamma = (1.0 + (1.0 - alpha) ** (1.0 / m)) / 2.0
    return LenthResult(float(pse), float(stats.t.ppf(1.0 - alpha / 2.0, df) * pse),
                       float(stats.t.ppf(gamma, df) * pse), df, alpha, m)


@dataclass(frozen=True)
class PlottedEffects:
    """What the Pareto, normal and half-normal plots of effects show.

    Attributes
    ----------
    table : DataFrame
        ``Term, Value, Significant``: standardized effects (t-values) when
        the error has degrees of freedom, otherwise the effects. Terms are
        named by factor letters (``A*B``), the charts' short form, with the
        factor key printed beside the chart; ``Label`` holds the name the
        tables use.
    standardized : bool
    critical : float
        t critical value, or Lenth's ME.
    scale : float
        Standard deviation of the reference line of the normal plots: 1 for
        standardized effects, Lenth's PSE otherwise.
    lenth : LenthResult or None
    alpha : float
    """

    table: pd.DataFrame
    standardized: bool
    critical: float
    scale: float
    lenth: LenthResult | None
    alpha: float

    @property
    def label(self) -> str:
        """Axis label of the plotted values."""
        return "Standardized Effect" if self.standardized else "Effect"


def plotted_effects(fit: FittedModel, alpha: float = 0.05) -> PlottedEffects:
    """Effects to plot for ``fit``, judged as Minitab judges them (t-test, or Lenth without error DF)."""
    coefficients = coefficient_table(fit).assign(Letters=[column.letters for column in fit.columns])
    rows = coefficients[[column.term is not None for column in fit.columns]]  # no constant, blocks, Ct Pt
    if fit.df_error > 0:
        rows = rows[np.isfinite(rows["T-Value"])]  # an exact fit (zero error SS) has no t-values
        if rows.empty:
            raise DoeInputError("the model fits the data exactly: there are no standardized effects to plot")
        critical = float(stats.t.ppf(1.0 - alpha / 2.0, fit.df_error))
        table = pd.DataFrame({"Term": rows["Letters"], "Value": rows["T-Value"],
                              "Significant": rows["P-Value"] < alpha, "Label": rows["Term"]})
        return PlottedEffects(table.reset_index(drop=True), True, critical, 1.0, None, alpha)
    rows = rows[rows["Effect"].notna()]
    if len(rows) < 2:
        raise DoeInputError("the model has no error degrees of freedom and fewer than two two-level effects "
                            "for Lenth's PSE: choose a smaller model")
    lenth = lenth_pse(rows["Effect"], alpha)
    table = pd.DataFrame({"Term": rows["Letters"], "Value": rows["Effect"],
                          "Significant": rows["Effect"].abs() > lenth.me, "Label": rows["Term"]})
    return PlottedEffects(table.reset_index(drop=True), False, lenth.me, lenth.pse, lenth, alpha)


def effect_sizes(fit: FittedModel) -> pd.DataFrame:
    """Terms by % contribution, largest first: ``Term, DF, Effect, Coef, Adj SS, Contribution``.

    Effect and Coef are given for single-column terms (Effect only where
    Minitab shows one). Contribution is sequential SS / total SS in percent,
    as in :func:`doe.analysis.anova.anova_table`.
    """
    total_ss = float(((fit.y - fit.y.mean()) ** 2).sum())
    params = np.asarray(fit.results.params, dtype=float)
    rows = []
    for test in term_tests(fit).to_dict("records"):
        indices = fit.term_columns[test["Source"]]
        single = fit.columns[indices[0]] if len(indices) == 1 else None
        coef = params[indices[0]] if single else np.nan
        rows.append({"Term": test["Source"], "DF": test["DF"],
                     "Effect": 2.0 * coef if single and single.has_effect else np.nan, "Coef": coef,
                     "Adj SS": test["Adj SS"], "Contribution": 100.0 * test["Seq SS"] / total_ss})
    table = pd.DataFrame(rows, columns=["Term", "DF", "Effect", "Coef", "Adj SS", "Contribution"])
    return table.sort_values("Contribution", ascending=False, kind="stable").reset_index(drop=True)
