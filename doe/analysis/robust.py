"""Robust parameter design: Taguchi's signal-to-noise ratios and response tables, dual responses, and the
control-by-noise interactions and transmitted variance of a combined array.

Signal-to-noise ratios of the n responses y of one control setting (Taguchi 1987; Phadke 1989, *Quality
Engineering Using Robust Design*, ch. 5; as Minitab's "Analyze Taguchi Design" prints them):

- smaller the better: S/N = -10 log10(mean(y^2))
- larger the better:  S/N = -10 log10(mean(1/y^2))
- nominal the best:   S/N = 10 log10(ybar^2 / s^2), s the sample standard deviation (n - 1)

Response tables (Minitab's layout): for each control factor the mean of the
per-setting statistic at each of its levels, then Delta (largest minus
smallest level mean) and Rank (1: the largest Delta).

Dual response (Vining and Myers 1990, J. Quality Technology 22): the mean and
ln(s) of each control setting fitted as two responses (:func:`setting_summary`
names them ``<y>_mean``, ``<y>_ln_sd``, ``<y>_sn``) over the control factors,
which the response optimizer then takes goals on.

Combined array (Montgomery, *Design and Analysis of Experiments*, the response
model approach to robust design): one model over control factors x and noise
factors z. With the noise factors independent, at their centre on average,
with standard deviations sigma_z, the mean is E[y] = f(x, z0) and the variance
transmitted to y is Var_z[y] = sum_j (df/dz_j)^2 sigma_zj^2 (+ sigma^2, the
residual variance, for measured data), df/dz_j taken at z0 by a central
difference over one half-range (exact for a model at most quadratic in z; a
z_j^2 term's own contribution, 2 b_jj^2 sigma_j^4 in coded units, is left out,
as in the first-order propagation of error).
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import pandas as pd

from ..errors import DoeInputError

SN_KINDS = ("smaller", "larger", "nominal")


def signal_to_noise(values, kind: str) -> float:
    """Taguchi's S/N ratio of one setting's responses (module docstring), in dB."""
    y = np.asarray(values, dtype=float)
    if kind == "smaller":
        return float(-10.0 * np.log10(np.mean(y ** 2)))
    if kind == "larger":
        return float(-10.0 * np.log10(np.mean(1.0 / y ** 2)))
    if kind == "nominal":
        return float(10.0 * np.log10(np.mean(y) ** 2 / np.var(y, ddof=1)))
    raise DoeInputError(f"S/N kind {kind!r}: choose one of {', '.join(SN_KINDS)}")


def _check_response(frame: pd.DataFrame, response: str, kind: str, source: str) -> np.ndarray:
    if response not in frame.columns:
        raise DoeInputError(f"{source}: no response column {response!r}")
    y = pd.to_numeric(frame[response], errors="coerce").to_numpy(dtype=float)
    bad = ~np.isfinite(y)
    if kind == "larger":
        bad |= y == 0
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        what = "zero (larger-the-better S/N divides by it)" if np.isfinite(y[row]) else "not a finite number"
        raise DoeInputError(f"{source}: data row {row + 1}, column {response}: value {frame[response].iloc[row]!r} "
                            f"is {what}")
    return y


def setting_summary(frame: pd.DataFrame, responses: Sequence[str], control: Sequence[str], kind: str,
                    source: str = "the data") -> pd.DataFrame:
    """One row per control setting (in order of first appearance): the control factors, ``n`` and for each
    response ``<y>_mean``, ``<y>_sd``, ``<y>_ln_sd`` and ``<y>_sn`` (S/N of ``kind``) over its runs."""
    if kind not in SN_KINDS:
        raise DoeInputError(f"--taguchi {kind!r}: choose one of {', '.join(SN_KINDS)}")
    missing = [name for name in control if name not in frame.columns]
    if missing:
        raise DoeInputError(f"{source}: no control factor column {missing[0]!r}")
    values = {r: _check_response(frame, r, kind, source) for r in responses}
    keys = frame[list(control)].astype(object)
    groups = keys.groupby(list(control), sort=False, dropna=False).indices
    rows = []
    for setting, index in groups.items():
        setting = setting if isinstance(setting, tuple) else (setting,)
        row = dict(zip(control, setting), n=len(index))
        for response, y in values.items():
            sample = y[index]
            sd = float(np.std(sample, ddof=1)) if len(sample) > 1 else np.nan
            row.update({f"{response}_mean": float(np.mean(sample)), f"{response}_sd": sd,
                        f"{response}_ln_sd": float(np.log(sd)) if sd > 0 else np.nan,
                        f"{response}_sn": (signal_to_noise(sample, kind) if kind != "nominal" or sd > 0
                                           else np.nan)})
        rows.append(row)
    summary = pd.DataFrame(rows)
    if (summary["n"] < 2).all() and kind == "nominal":
        raise DoeInputError("--taguchi nominal needs at least two runs per control setting (the outer array or "
                            "replicates) for the standard deviation")
    for response in responses:
        for column in (f"{response}_ln_sd", f"{response}_sn"):
            if summary[column].isna().any() and (summary["n"] > 1).all():
                i = int(np.flatnonzero(summary[column].isna())[0])
                raise DoeInputError(f"{source}: control setting {i + 1} ({', '.join(f'{c}={summary[c].iloc[i]}' for c in control)}) "
                                    f"has a constant {response}: its standard deviation is 0, so {column} is not "
                                    "finite")
    return summary


def response_table(summary: pd.DataFrame, control: Sequence[str], statistic: str) -> pd.DataFrame:
    """Taguchi's response table of ``statistic`` (a column of :func:`setting_summary`): Level 1, 2, ... (the
    levels in sorted order), Delta and Rank, one column per control factor (Minitab's layout)."""
    means = {name: summary.groupby(name, sort=True)[statistic].mean() for name in control}
    depth = max(len(m) for m in means.values())
    table = {"Level": [str(i + 1) for i in range(depth)] + ["Delta", "Rank"]}
    deltas = {name: float(m.max() - m.min()) for name, m in means.items()}
    order = sorted(control, key=lambda name: -deltas[name])
    for name, m in means.items():
        column = list(m.to_numpy(dtype=float)) + [np.nan] * (depth - len(m))
        table[name] = column + [deltas[name], float(order.index(name) + 1)]
    frame = pd.DataFrame(table)
    frame.attrs["levels"] = {name: [str(v) for v in m.index] for name, m in means.items()}
    return frame


def main_effects_figure(summary: pd.DataFrame, control: Sequence[str], response: str, kind: str):
    """Main-effects plots of the means and of the S/N ratios (one panel per control factor, two rows), in the
    workbench's figure theme (:func:`doe.reporting.plots._common.figure_theme`)."""
    from ..reporting.plots._common import themed

    return themed(_main_effects_figure)(summary, control, response, kind)


def _main_effects_figure(summary: pd.DataFrame, control: Sequence[str], response: str, kind: str):
    from ..reporting.plots._common import new_figure

    figure = new_figure(max(4.0, 2.6 * len(control)), 5.2, layout="constrained")
    axes = figure.subplots(2, len(control), squeeze=False, sharey="row")
    for row, (statistic, label) in enumerate(((f"{response}_mean", f"mean of {response}"),
                                              (f"{response}_sn", f"S/N ({kind} the better)" if kind != "nominal"
                                               else "S/N (nominal the best)"))):
        grand = summary[statistic].mean()
        for col, name in enumerate(control):
            means = summary.groupby(name, sort=True)[statistic].mean()
            ax = axes[row][col]
            ax.plot([str(v) for v in means.index], means.to_numpy(), marker="o")
            ax.axhline(grand, color="grey", linestyle="--", linewidth=0.8)
            ax.set_xlabel(name)
            if col == 0:
                ax.set_ylabel(label)
    figure.suptitle(f"Main effects plots for means and S/N ratios: {response}")
    return figure


def control_by_noise(coefficients: pd.DataFrame, fit, noise: Sequence[str]) -> pd.DataFrame:
    """The rows of a coded-coefficients table whose term holds both a control and a noise factor."""
    letters = {f.letter: f.name for f in fit.factors}
    keep = []
    for term in fit.terms:
        names = {letters[letter] for letter in term.letters}
        if len(names) > 1 and names & set(noise) and names - set(noise):
            keep.append(fit.label(term))
    return coefficients[coefficients["Term"].astype(str).isin(keep)].reset_index(drop=True)


def transmitted_variance(fit, settings: pd.DataFrame, noise: Sequence[str],
                         noise_sd: Mapping[str, float] | None = None, residual_variance: float = 0.0) -> pd.DataFrame:
    """Mean, transmitted and total standard deviation at each row of ``settings`` (control factors, natural
    units) with the noise factors at their centre (module docstring). ``noise_sd``: standard deviation of
    each noise factor in natural units (default its half-range: sigma 1 in coded units)."""
    noise_sd = dict(noise_sd or {})
    factors = {f.name: f for f in fit.factors}
    unknown = [name for name in list(noise) + list(noise_sd) if name not in factors]
    if unknown:
        raise DoeInputError(f"noise factor {unknown[0]!r} is not a factor of the model")
    base = settings.reset_index(drop=True).copy()
    for name in noise:
        factor = factors[name]
        if not factor.is_continuous:
            raise DoeInputError(f"noise factor {name} is categorical: the transmitted variance needs continuous "
                                "noise factors")
        base[name] = factor.center
    mean = fit.predict(base)
    variance = np.zeros(len(base))
    for name in noise:
        factor = factors[name]
        sd = noise_sd.get(name, factor.half_range)
        if not (np.isfinite(sd) and sd > 0):
            raise DoeInputError(f"--noise-sd {name}={sd!r}: a standard deviation must be a positive number")
        up, down = base.copy(), base.copy()
        up[name], down[name] = factor.center + factor.half_range, factor.center - factor.half_range
        slope = (fit.predict(up) - fit.predict(down)) / (2.0 * factor.half_range)  # per natural unit
        variance += (slope * sd) ** 2
    table = base.drop(columns=list(noise))
    table["Mean"] = mean
    table["SD transmitted"] = np.sqrt(variance)
    table["SD total"] = np.sqrt(variance + residual_variance)
    return table
