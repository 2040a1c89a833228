"""Robust seat: the cushion that is best across the occupants, against the cushion tuned for the median one.

A 5 x 10 full factorial of cushion stiffness (40-200 kN/m in steps of 40) and damping (200-2000 N s/m in steps
of 200; the ranges of the ``seat_cushion`` study), 50 cushions, every cushion evaluated over the same occupants (common random numbers): the body
masses of 2000 men drawn from the ANSUR II survey moments (``ansur2_male``, seed 1; 200 in the quick study),
each the reference body M5 brought to that mass by the designs' mass rule, as ``seat_cushion`` builds its
occupants and as ``doe run --occupants FILE:N`` builds occupants given by body mass. So every preset
(``calibrated``, ``human``) applies to the occupants unchanged. The floor spectrum is EM6 (input spectral
class of EN ISO 7096:2000), the seat metric the SEAT value, by the occupant stage of ``doe run --occupants``
(:mod:`doe.experiment.occupants`).

The robust optimum is the design's cushion of the lowest 95th-percentile SEAT over the occupants; the
nominal optimum is the design's cushion of the lowest SEAT for the median occupant (the drawn occupant of
median body mass). Both are compared at the occupants of the 5th, 50th and 95th percentile of body mass
(the drawn occupants nearest to those masses), and over the whole population (SEAT p05, mean, p95).

Preset: the ``si`` unit preset unless another is asked for, as in the ``seat_cushion`` study (under
``paper`` the bodies resonate at about half the measured frequency). The survey moments are unverified
against the report's own tables (the moments file says so); the occupants are men only.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from doe.experiment.apply import apply_seat_factors
from doe.experiment.designs import make_design
from doe.experiment.occupants import Occupants, OccupantStage, draw_occupants
from doe.reporting.plots._common import themed
from doe.reporting.report import Report
from doe.response.spectra import named_spectrum
from doe.studies.seat_cushion import model_options
from doe.studykit.findings import preset_label, result_findings
from doe.studykit.study import StudyOptions, script_main, write_study

NAME = "robust_seat"
SPECTRUM = "EM6"
REFERENCE_SUBJECT = "M5"
SURVEY, OCCUPANTS, OCCUPANTS_QUICK, SEED = "ansur2_male", 2000, 200, 1
CUSHION = ("seat_k_N_m", "seat_c_N_s_m")
FACTORS = ("seat_k_N_m=40000,80000,120000,160000,200000",
           "seat_c_N_s_m=" + ",".join(str(c) for c in range(200, 2001, 200)))
MASS_PERCENTILES = (5, 50, 95)
ROBUST, NOMINAL = "robust (lowest SEAT p95 over the occupants)", "nominal (lowest SEAT for the median occupant)"


def survey_occupants(n: int, seed: int = SEED) -> Occupants:
    """The body masses of ``n`` persons drawn from the survey (:func:`draw_occupants`), as occupants given by
    body mass (each the reference subject at that mass)."""
    drawn = draw_occupants(f"{SURVEY}:{n}", seed=seed)
    people = pd.DataFrame({"occupant": drawn.people["occupant"], "body_mass": drawn.people["mass_kg"]})
    return Occupants(f"{SURVEY} (body masses)", "mass", people, drawn.seed)


def percentile_occupants(people: pd.DataFrame) -> dict[int, int]:
    """The occupant (id) nearest to each body-mass percentile of the drawn occupants (the first on a tie)."""
    mass = people["mass_kg"].to_numpy()
    targets = np.percentile(mass, MASS_PERCENTILES)
    return {p: int(people["occupant"].iloc[int(np.argmin(np.abs(mass - t)))]) for p, t in zip(MASS_PERCENTILES, targets)}


def compare_seats(runs: pd.DataFrame, table: pd.DataFrame, people: pd.DataFrame) -> pd.DataFrame:
    """The robust and the nominal optimum (module docstring), each with SEAT at the mass-percentile occupants
    and the SEAT statistics over all occupants. ``people``: ``occupant`` and ``mass_kg``; ``table``: one row
    per (``RunOrder``, ``occupant``) with ``mass_kg`` and ``seat_value``."""
    chosen = percentile_occupants(people)
    median = table[table["occupant"] == chosen[50]]
    picks = {ROBUST: int(runs.loc[runs["seat_value_p95"].idxmin(), "RunOrder"]),
             NOMINAL: int(median.loc[median["seat_value"].idxmin(), "RunOrder"])}
    rows = []
    for label, run_order in picks.items():
        run = runs[runs["RunOrder"] == run_order].iloc[0]
        seats = table[table["RunOrder"] == run_order].set_index("occupant")
        row = {"seat": label, **{name: run[name] for name in CUSHION}}
        for p in MASS_PERCENTILES:
            row[f"mass_kg_p{p:02d}_occupant"] = float(seats.loc[chosen[p], "mass_kg"])
            row[f"seat_value_at_p{p:02d}_mass"] = float(seats.loc[chosen[p], "seat_value"])
        row.update({f"seat_value_{s}": run[f"seat_value_{s}"] for s in ("p05", "mean", "p95", "sd")})
        rows.append(row)
    return pd.DataFrame(rows)


@themed
def seat_by_mass_figure(table: pd.DataFrame, comparison: pd.DataFrame):
    from matplotlib.figure import Figure

    figure = Figure(figsize=(6.4, 4.2), layout="constrained")
    ax = figure.subplots()
    for (_, row), marker in zip(comparison.iterrows(), ("o", "s")):
        seats = table[(table[CUSHION[0]] == row[CUSHION[0]]) & (table[CUSHION[1]] == row[CUSHION[1]])]
        ax.scatter(seats["mass_kg"], seats["seat_value"], s=6, marker=marker, alpha=0.5,
                   label=f"{row['seat'].split(' (')[0]}: k = {row[CUSHION[0]]:,.0f} N/m, c = {row[CUSHION[1]]:,.0f} N s/m")
    ax.set_xlabel("occupant body mass, kg")
    ax.set_ylabel(f"SEAT value ({SPECTRUM})")
    ax.legend(fontsize=8)
    return figure


@themed
def seat_p95_map_figure(runs: pd.DataFrame, comparison: pd.DataFrame):
    """SEAT p95 over the occupants at every cushion of the grid (stiffness x damping), both seats marked."""
    from matplotlib.figure import Figure

    grid = runs.pivot_table(index=CUSHION[1], columns=CUSHION[0], values="seat_value_p95")
    figure = Figure(figsize=(6.4, 4.4), layout="constrained")
    ax = figure.subplots()
    mesh = ax.pcolormesh(grid.columns / 1000.0, grid.index, grid.to_numpy(), shading="nearest", cmap="viridis")
    figure.colorbar(mesh, ax=ax, label="SEAT p95 over the occupants")
    for (_, row), marker in zip(comparison.iterrows(), ("o", "s")):
        ax.scatter(row[CUSHION[0]] / 1000.0, row[CUSHION[1]], marker=marker, s=70, facecolors="none",
                   edgecolors="white", linewidths=1.5, label=row["seat"].split(" (")[0])
    ax.set_xlabel("cushion stiffness, kN/m")
    ax.set_ylabel("cushion damping, N s/m")
    ax.legend(fontsize=8, loc="upper right")
    return figure


def evaluate(options: StudyOptions):
    """(design, occupants, per-run statistics, per-occupant table) under the study's setup."""
    computed = model_options(options)
    design = make_design("full", list(FACTORS), seed=1)
    occupants = survey_occupants(OCCUPANTS_QUICK if options.quick else OCCUPANTS)
    spectrum = named_spectrum(SPECTRUM)
    setup = computed.run_setup(subject=REFERENCE_SUBJECT)
    stage = OccupantStage.prepare(occupants, design, apply_seat_factors(design), spectrum, setup)
    runs, table = stage.evaluate(design, spectrum, setup.fmin_hz, setup.fmax_hz, setup.backend)
    table = table.rename(columns={"body_mass": "mass_kg"}).merge(runs[["RunOrder", *CUSHION]], on="RunOrder")
    return design, occupants, runs, table


def run(options: StudyOptions = StudyOptions()) -> dict:
    computed = model_options(options)
    design, occupants, runs, table = evaluate(options)
    people = occupants.people.rename(columns={"body_mass": "mass_kg"})
    comparison = compare_seats(runs, table, people)
    report = Report("Robust seat: the cushion for every occupant against the cushion for the median one",
                    computed.manifest(NAME, design=design.attrs.get("design_spec")), computed.presets,
                    question=("Which cushion gives the lowest SEAT across the occupants who will ride on it, and "
                              "how much worse is the cushion tuned for the median occupant for the lightest and "
                              "heaviest riders?"))
    report.add_text("Design, occupants and presets", __doc__.split("\n\n", 1)[1] + (
        f"\n\nThis run: {len(design)} cushions x {occupants.n} occupants (body mass "
        f"{people.mass_kg.min():.1f}-{people.mass_kg.max():.1f} kg); presets: {computed.presets}."))
    report.add_table("seats", comparison, "The robust and the nominal optimum, SEAT at the 5th, 50th and 95th "
                     "percentile occupant (by body mass) and over the occupants", max_pdf_rows=None)
    report.add_figure(seat_by_mass_figure(table, comparison), "SEAT value against occupant body mass, both seats",
                      name="figure-seat-value-by-mass")
    report.add_figure(seat_p95_map_figure(runs, comparison), f"SEAT p95 over the occupants at every cushion of the "
                      f"design ({SPECTRUM}), the robust (circle) and the nominal (square) seat",
                      name="figure-seat-value-p95-by-cushion")
    statistics = [c for c in runs.columns if c.startswith("seat_value_")]
    report.add_table("runs", runs[["RunOrder", *CUSHION, *statistics]], "Every cushion: SEAT statistics over "
                     "the occupants")
    findings = []
    for row in comparison.itertuples(index=False):
        findings.append(("seat", f"{row.seat}: k = {row.seat_k_N_m:,.0f} N/m, c = {row.seat_c_N_s_m:,.0f} N s/m",
                         f"SEAT {row.seat_value_at_p05_mass:.3f} / {row.seat_value_at_p50_mass:.3f} / "
                         f"{row.seat_value_at_p95_mass:.3f} at the 5th / 50th / 95th percentile occupant; "
                         f"p95 over the occupants {row.seat_value_p95:.3f}"))
    robust, nominal = comparison.iloc[0], comparison.iloc[1]
    costs = [f"{100 * (nominal[f'seat_value_at_p{p:02d}_mass'] / robust[f'seat_value_at_p{p:02d}_mass'] - 1):+.1f} %"
             for p in (5, 95)]
    findings.append(("cost of the average-person seat", "the nominal against the robust seat, lightest and "
                     "heaviest riders", f"SEAT {costs[0]} at the 5th and {costs[1]} at the 95th percentile occupant"))
    softest = runs[CUSHION[0]].min()
    if (comparison[CUSHION[0]] == softest).all():
        findings.append(("stiffness", "both seats at the softest cushion of the range",
                         f"k = {softest:,.0f} N/m: on {SPECTRUM} a softer cushion isolates every occupant better; "
                         "the range's lower end stands for the design limit (static deflection, not modelled)"))
    report.set_findings(result_findings(findings, preset_label(computed)))
    return write_study(report, options, NAME, computed, design=design.attrs.get("design_spec"),
                       floor_spectrum=SPECTRUM, occupants=occupants.identity)


if __name__ == "__main__":
    raise SystemExit(script_main(NAME, run))
