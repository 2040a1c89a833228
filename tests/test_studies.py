"""Every study on its reduced grid: rows, columns, and metric values against the solver called directly."""

import re

import numpy as np
import pandas as pd
import pytest

from doe.model.body import body_models
from doe.studykit.claims import CLAIM_COLUMNS, FAILS, HOLDS, MIXED
from doe.response.metrics import METRIC_COLUMNS, body_metrics
from doe.studykit.study import StudyOptions, run_study

from conftest import assert_clean_error, run_cli


@pytest.fixture(scope="module")
def written(quick_results):
    return quick_results.written


def pdf_page_count(path) -> int:
    data = path.read_bytes()
    assert data.startswith(b"%PDF") and data.rstrip().endswith(b"%%EOF")
    return len(re.findall(rb"/Type\s*/Page\b", data))


def test_every_study_writes_a_report_a_manifest_and_tables(written):
    for name, paths in written.items():
        # quick runs write beside the full study's results, never over them
        assert paths["report"].name == "report.pdf" and paths["report"].parent.name == f"{name}-quick"
        assert pdf_page_count(paths["report"]) >= 3, name
        manifest = pd.read_json(paths["manifest"], typ="series")
        assert manifest["study"] == name and "published" in manifest["presets"]
        assert any(p.suffix == ".csv" for p in paths.values()), name


def test_paper_tables_reproduce_the_print(written):
    deviations = pd.read_csv(written["paper_tables"]["deviations"])
    assert list(deviations.table) == [f"Table {i}" for i in range(8, 14)]
    assert deviations.max_rel_deviation.max() < 3e-5  # ERRATA: below 3e-5 for every subject
    assert len(pd.read_csv(written["paper_tables"]["params"])) == 36


def _check_claims(path):
    claims = pd.read_csv(path, dtype={"section": str})
    assert tuple(claims.columns) == CLAIM_COLUMNS
    assert set(claims.verdict) <= {HOLDS, FAILS, MIXED}
    assert claims.evidence.str.contains(r"\d+ of \d+").all()
    return claims


def test_paper_mass_metrics_equal_the_solver(written):
    paths = written["paper_mass"]
    metrics = pd.read_csv(paths["metrics"])
    direct = body_metrics(body_models())
    assert list(metrics.subject) == list(direct.subject)
    for column in METRIC_COLUMNS:
        np.testing.assert_allclose(metrics[column], direct[column], rtol=1e-12, err_msg=column)
    curves = pd.read_csv(paths["curves"])
    assert len(curves) == 9 * StudyOptions(quick=True).curve_points
    claims = _check_claims(paths["claims"])
    assert claims.section.eq("3.1").all() and len(claims) == 2 * 5  # five claims, each on peaks and on curves
    assert (claims.basis.to_numpy()[::2] == "peak").all() and (claims.basis.to_numpy()[1::2] == "curve").all()


@pytest.mark.parametrize("study, scale, element", [("paper_stiffness", "k4_scale", "K4"),
                                                    ("paper_damping", "damping_scale", "all dampers")])
def test_sweep_metrics_equal_the_solver_on_a_scaled_body(written, study, scale, element):
    metrics = pd.read_csv(written[study]["metrics"])
    assert len(metrics) == 27 and set(metrics[scale]) == {0.5, 1.0, 1.5}
    model = body_models()
    if scale == "k4_scale":
        scaled = model.scaled(stiffness_scale=[1, 1, 1, 1.5])
    else:
        scaled = model.scaled(damping_scale=1.5)
    direct = body_metrics(scaled)
    rows = metrics[metrics[scale] == 1.5].reset_index(drop=True)
    for column in METRIC_COLUMNS:
        np.testing.assert_allclose(rows[column], direct[column], rtol=1e-12, err_msg=f"{element} {column}")
    claims = _check_claims(written[study]["claims"])
    assert len(claims) >= 4
    assert (pd.read_csv(written[study]["curves"]).groupby("condition").size() == 60).all()


def test_factorial_runs_and_anova(written):
    paths = written["factorial"]
    runs = pd.read_csv(paths["runs"])
    assert len(runs) == 81
    assert {"StdOrder", "RunOrder", "PtType", "Blocks", "age_group", "weight_class", "k4_scale",
            "damping_scale"} <= set(runs.columns)
    # One run against the solver: age group 3, high weight is M9; K4 x0.5, dampers x1.5.
    row = runs[(runs.age_group == 3) & (runs.weight_class == "high") & (runs.k4_scale == 0.5)
               & (runs.damping_scale == 1.5)]
    m9 = body_models().take([8]).scaled(stiffness_scale=[1, 1, 1, 0.5], damping_scale=1.5)
    direct = body_metrics(m9)
    for column in METRIC_COLUMNS:
        assert row[column].iloc[0] == pytest.approx(direct[column].iloc[0], rel=1e-12), column
    for response in ("peak_stht", "resonance_hz", "peak_am_kg"):
        anova = pd.read_csv(paths[f"{response}_anova"])
        assert list(anova.columns) == ["Source", "DF", "Adj SS", "Adj MS", "F-Value", "P-Value", "Contribution"]
        assert anova.set_index("Source").loc["Total", "DF"] == 80
    _check_claims(paths["claims"])


def test_response_surface_outputs(written):
    paths = written["response_surface"]
    runs = pd.read_csv(paths["runs"])
    assert set(runs.age_group) == {1, 2, 3} and len(runs) % 3 == 0
    assert set(runs.PtType) == {-1, 0, 1}
    stationary = pd.read_csv(paths["stationary"])
    assert len(stationary) == 9
    assert all(kind in {"maximum", "minimum", "saddle point"} or kind.startswith("ridge") for kind in stationary.Type)
    optimum = pd.read_csv(paths["optimum"])
    assert len(optimum) == 9
    assert optimum.k4_scale.between(0.5, 1.5).all() and optimum.damping_scale.between(0.5, 1.5).all()
    # Issue 13, fix 1: no confirmed optimum is worse than the best run of its design at the same body mass (the
    # held factor), checked against runs.csv itself; and none is flagged.
    for row in optimum.itertuples(index=False):
        same = runs[(runs.age_group == row.age_group) & np.isclose(runs.body_mass, row.body_mass)]
        assert row.simulated_peak_stht <= same.peak_stht.min() + 1e-12, (row.age_group, row.body_mass)
    assert not optimum.worse_than_design.any()
    # The confirmation run is the solver at the optimum: recompute one independently.
    first = optimum.iloc[0]
    body = (body_models().take([1]).with_body_mass(first.body_mass, rule="geometric")  # the designs' default
            .scaled(stiffness_scale=[1, 1, 1, first.k4_scale], damping_scale=first.damping_scale))
    assert first.simulated_peak_stht == pytest.approx(body_metrics(body).peak_stht.iloc[0], rel=1e-12)


def test_sensitivity_outputs(written):
    paths = written["sensitivity"]
    sobol = pd.read_csv(paths["sobol_indices"])
    assert list(sobol.columns) == ["metric", "factor", "S1", "S1_conf", "ST", "ST_conf"]
    assert len(sobol) == 3 * 4
    assert len(pd.read_csv(paths["band_share"])) == 1


def test_other_presets_write_beside_the_default(tmp_path):
    paths = run_study("paper_mass", StudyOptions(out_root=tmp_path, quick=True, units="si", axes="derived"))
    assert paths["report"].parent.name == "paper_mass-derived-si-quick"
    metrics = pd.read_csv(paths["metrics"])
    direct = body_metrics(body_models(axes="derived", units="si"))
    np.testing.assert_allclose(metrics.resonance_hz, direct.resonance_hz, rtol=1e-12)


def test_study_cli(tmp_path):
    result = run_cli("study", "paper_tables", "--quick", "--out", tmp_path)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == f"paper_tables: {tmp_path / 'paper_tables-quick' / 'report.pdf'}"
    assert_clean_error(run_cli("study", "nonsense"), "nonsense")


@pytest.mark.parametrize("name", ["factorial", "paper_mass"])
def test_a_rerun_writes_the_same_bytes(name, quick_results):
    """The study run again over the session's quick reproduce (its first run, in the same folder, as a user
    reruns it) writes the same bytes, file by file."""
    from dataclasses import replace

    first = {key: path.read_bytes() for key, path in quick_results.written[name].items()}
    options = replace(StudyOptions(out_root=quick_results.root, quick=True), results_index=True)  # as reproduce
    second = run_study(name, options)
    assert first.keys() == second.keys()
    for key in first:
        assert second[key] == quick_results.written[name][key], key
        assert first[key] == second[key].read_bytes(), key


def test_seat_cushion_outputs(written):
    from doe.response.seat import SeatModel, seat_metrics
    from doe.response.spectra import named_spectrum

    paths = written["seat_cushion"]
    manifest = pd.read_json(paths["manifest"], typ="series")
    assert "units=si" in manifest["presets"]  # the study's preset (its docstring says why)
    runs = pd.read_csv(paths["runs"])
    assert runs.seat_k_N_m.between(40000, 200000).all() and runs.body_mass.between(52, 115).all()
    # One run against the solver, the reference body scaled to the run's mass on that cushion.
    row = runs.iloc[0]
    body = body_models(units="si").take([4]).with_body_mass([row.body_mass], rule="geometric")  # designs' default
    seat = SeatModel.from_values(seat_k_N_m=row.seat_k_N_m, seat_c_N_s_m=row.seat_c_N_s_m)
    assert row.seat_value == pytest.approx(seat_metrics(body, seat, named_spectrum("EM6"))["seat_value"][0],
                                           rel=1e-12)
    cushion = pd.read_csv(paths["cushion"])
    assert len(cushion) == 2 and cushion.chosen.sum() == 1
    chosen = cushion[cushion.chosen].iloc[0]
    assert chosen.composite_desirability == cushion.composite_desirability.max()
    check = pd.read_csv(paths["time_domain_check"])
    assert list(check.occupant) == ["light", "heavy"]
    # Periodic steady state of a synthetic record vs the spectral integral: the same lines, up to the
    # bilinear filters (0.1 % at 1 kHz below 20 Hz) and the trapezoidal rule.
    assert check.relative_difference.abs().max() < 5e-3
