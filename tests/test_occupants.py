"""Issue 21 item 1: ``doe run --occupants`` evaluates every seat over the same drawn occupants."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from conftest import assert_clean_error, run_main

from doe.experiment.apply import apply_seat_factors
from doe.experiment.occupants import STATISTICS, draw_occupants, occupant_subjects
from doe.experiment.run import run_design
from doe.experiment.setup import make_setup
from doe.response.spectra import named_spectrum
from doe.response.seat import SEAT_METRIC_COLUMNS

SEATS = pd.DataFrame({"RunOrder": [1, 2, 3], "seat_k_N_m": [20000.0, 40000.0, 80000.0],
                      "seat_c_N_s_m": [300.0, 800.0, 500.0]})


@pytest.fixture(scope="module")
def occupant_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("occ")
    design = folder / "seats.csv"
    SEATS.to_csv(design, index=False)
    occupants = draw_occupants("ansur2_male:25", seed=7)
    frame = run_design(design, folder / "run", floor_psd="EM6", occupants=occupants, executor="serial",
                       progress=False)
    return folder, occupants, frame, pd.read_csv(folder / "run" / "occupants.csv")


def test_per_run_statistics_equal_the_per_occupant_table(occupant_run):
    folder, occupants, frame, table = occupant_run
    runs = pd.read_csv(folder / "run" / "runs.csv")
    assert len(table) == 3 * 25
    for metric in SEAT_METRIC_COLUMNS:
        grouped = table.groupby("RunOrder")[metric]
        expected = {"mean": grouped.mean(), "sd": grouped.std(ddof=1),
                    "p05": grouped.quantile(0.05), "p95": grouped.quantile(0.95),
                    "sn": grouped.apply(lambda y: -10 * np.log10((y ** 2).mean()))}
        for statistic in STATISTICS:
            recomputed = expected[statistic].loc[runs["RunOrder"]].to_numpy()
            assert runs[f"{metric}_{statistic}"].to_numpy() == pytest.approx(recomputed, rel=1e-12), (metric,
                                                                                                       statistic)
    manifest = json.loads((folder / "run" / "manifest.json").read_text())
    assert manifest["occupants"]["n"] == 25 and manifest["occupants"]["seed"] == 7
    assert manifest["options"]["occupants"]["sha256"] == occupants.identity["sha256"]


def test_every_run_sees_the_same_occupants(occupant_run):
    _, occupants, _, table = occupant_run
    people = [g.drop(columns=["RunOrder", *SEAT_METRIC_COLUMNS]).reset_index(drop=True)
              for _, g in table.groupby("RunOrder")]
    for other in people:
        pd.testing.assert_frame_equal(other, people[0])
    assert list(people[0]["occupant"]) == list(range(1, 26))
    assert people[0]["mass_kg"].to_numpy() == pytest.approx(occupants.people["mass_kg"].to_numpy(), rel=1e-15)
    # The same seed draws the same people again.
    again = draw_occupants("ansur2_male:25", seed=7)
    pd.testing.assert_frame_equal(again.people, occupants.people)


def test_an_occupant_equals_doe_run_of_a_one_row_design_at_that_body(occupant_run, tmp_path):
    _, occupants, _, table = occupant_run
    subjects = tmp_path / "occupants_subjects.csv"
    occupant_subjects(occupants).to_csv(subjects, index=False, float_format="%.17g")
    row = table[(table["RunOrder"] == 2) & (table["occupant"] == 4)].iloc[0]
    one = pd.DataFrame({"subject": ["O4"], "seat_k_N_m": [40000.0], "seat_c_N_s_m": [800.0]})
    single = run_design(one, subjects=subjects, axes="derived", floor_psd="EM6", executor="serial", progress=False)
    for metric in SEAT_METRIC_COLUMNS:
        assert single[metric].iloc[0] == pytest.approx(row[metric], rel=1e-9), metric


def test_body_masses_alone(tmp_path):
    people = tmp_path / "people.csv"
    pd.DataFrame({"body_mass": [55.0, 80.0, 105.0]}).to_csv(people, index=False)
    occupants = draw_occupants(f"{people}:3", seed=1)
    frame = run_design(SEATS, floor_psd="EM6", occupants=occupants, executor="serial", progress=False)
    # Occupant 3 (105 kg) on seat 1 is the reference subject at body_mass 105 in a one-row design.
    one = pd.DataFrame({"body_mass": [105.0], "seat_k_N_m": [20000.0], "seat_c_N_s_m": [300.0]})
    single = run_design(one, floor_psd="EM6", executor="serial", progress=False)
    others = run_design(pd.DataFrame({"body_mass": [55.0, 80.0], "seat_k_N_m": [20000.0] * 2,
                                      "seat_c_N_s_m": [300.0] * 2}), floor_psd="EM6", executor="serial",
                        progress=False)
    values = np.r_[others["seat_value"].to_numpy(), single["seat_value"].to_numpy()]
    assert frame["seat_value_mean"].iloc[0] == pytest.approx(values.mean(), rel=1e-12)
    assert frame["seat_value_sd"].iloc[0] == pytest.approx(values.std(ddof=1), rel=1e-12)


@pytest.mark.parametrize("occupants, fragments", [
    ("nosuchsurvey:10", ["nosuchsurvey", "neither a survey"]),
    ("ansur2_male:0", ["N '0'", "at least 1"]),
    ("ansur2_male:1e12", ["1,000,000,000,000 occupants", "memory"]),
])
def test_bad_occupant_sources(tmp_path, capsys, occupants, fragments):
    design = tmp_path / "seats.csv"
    SEATS.to_csv(design, index=False)
    out = tmp_path / "out"
    result = run_main(capsys, None, "run", design, "--floor-psd", "EM6", "--occupants", occupants, "--out", out)
    assert_clean_error(result, *fragments)
    assert not out.exists()


def test_negative_mass_and_design_without_seat_factors(tmp_path, capsys):
    design = tmp_path / "seats.csv"
    SEATS.to_csv(design, index=False)
    people = tmp_path / "people.csv"
    pd.DataFrame({"body_mass": [70.0, -60.0]}).to_csv(people, index=False)
    out = tmp_path / "out"
    result = run_main(capsys, None, "run", design, "--floor-psd", "EM6", "--occupants", f"{people}:2", "--out", out)
    assert_clean_error(result, "row 2, column body_mass", "-60")
    assert not out.exists()
    no_seats = tmp_path / "body.csv"
    pd.DataFrame({"damping_scale": [0.8, 1.2]}).to_csv(no_seats, index=False)
    result = run_main(capsys, None, "run", no_seats, "--floor-psd", "EM6", "--occupants", "ansur2_male:5",
                      "--out", out)
    assert_clean_error(result, "no seat factors")
    assert not out.exists()


def _readme_blocks():
    import re
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    section = readme[readme.index("### Robust seat design: occupants as noise"):]
    section = section[:section.index("\n## ")]
    return section, re.findall(r"```(sh|text)\n(.*?)```", section, flags=re.S)


def test_readme_robust_seat_examples_run_as_written(tmp_path, capsys, monkeypatch):
    import shlex

    monkeypatch.chdir(tmp_path)
    section, blocks = _readme_blocks()
    commands = []
    for language, text in blocks:  # transcript lines ($ ...), or a block that is a list of commands
        lines = text.replace("\\\n", " ").splitlines() if language == "sh" else []
        commands += [line[2:] for line in lines if line.startswith("$ ")] or [line for line in lines
                                                                             if line.startswith("doe ")]
    outputs = []
    for command in commands:
        words = shlex.split(command)
        assert words[0] == "doe"
        result = run_main(capsys, None, *words[1:])
        assert result.returncode == 0, (command, result.stderr)
        outputs.append(result.stdout)
    runs = pd.read_csv(tmp_path / "robust" / "runs.csv").sort_values("StdOrder")
    shown = [line.strip("|").split("|") for line in section.splitlines() if line.startswith("| 2") or
             line.startswith("| 5") or line.startswith("| 8")]
    columns = ["seat_k_N_m", "seat_c_N_s_m", "seat_value_mean", "seat_value_p05", "seat_value_p95", "seat_value_sn"]
    assert len(shown) == len(runs) == 9
    for row, (_, run) in zip(shown, runs.iterrows()):
        assert [float(x) for x in row] == [round(float(run[c]), 3) for c in columns]
    assert (tmp_path / "robust" / "occupants.csv").is_file()
    # the optimizer's printout, written to the analysis folder's session (the README runs it --quiet)
    session = (tmp_path / "robust" / "analysis" / "session.txt").read_text()
    assert "seat_k_N_m  seat_c_N_s_m\n     20000        783.52" in outputs[2] + session
    sn_table = [text for language, text in blocks if language == "text"][0]
    assert sn_table.strip() in outputs[-1]



def _many_seats(n_runs: int) -> pd.DataFrame:
    return pd.DataFrame({"RunOrder": np.arange(1, n_runs + 1), "seat_k_N_m": np.linspace(20000.0, 90000.0, n_runs),
                         "seat_c_N_s_m": np.linspace(300.0, 1500.0, n_runs)})


def test_the_occupant_stage_runs_in_chunks_and_resumes_to_the_same_bytes(tmp_path, monkeypatch):
    """Pairs are evaluated chunk by chunk (at most PAIRS_PER_CHUNK a chunk); an interrupted run keeps its
    finished chunks and resumes to the bytes of an uninterrupted one."""
    import doe.experiment.occupants as occupants_module
    from test_run import FailingExecutor

    monkeypatch.setattr(occupants_module, "PAIRS_PER_CHUNK", 2 * 25)  # two runs of 25 occupants a chunk
    seats, occupants = _many_seats(7), draw_occupants("ansur2_male:25", seed=7)
    reference = run_design(seats, tmp_path / "reference", floor_psd="EM6", occupants=occupants,
                           executor="serial", progress=False)
    assert json.loads((tmp_path / "reference" / "manifest.json").read_text())["execution"]["chunks"] == 4
    whole = occupants_module.OccupantStage.prepare(occupants, seats, apply_seat_factors(seats),
                                                   named_spectrum("EM6"), make_setup())
    expected, _ = whole.evaluate(seats, named_spectrum("EM6"), 0.5, 20.0)  # every pair at once
    for column in occupants_module.statistic_columns():
        assert reference[column].to_numpy() == pytest.approx(expected[column].to_numpy(), rel=1e-12), column
    out = tmp_path / "interrupted"
    with pytest.raises(RuntimeError, match="worker lost"):
        run_design(seats, out, floor_psd="EM6", occupants=occupants, executor=FailingExecutor(2), progress=False)
    assert len(list((out / "chunks").glob("chunk-*.npz"))) == 2 and not (out / "occupants.csv").exists()
    run_design(seats, out, floor_psd="EM6", occupants=occupants, executor="serial", progress=False)
    assert json.loads((out / "manifest.json").read_text())["execution"]["chunks_resumed"] == 2
    for name in ("runs.csv", "occupants.csv"):
        assert (out / name).read_bytes() == (tmp_path / "reference" / name).read_bytes(), name


def test_the_occupant_stage_on_a_dask_cluster_equals_the_serial_run(tmp_path):
    distributed = pytest.importorskip("distributed")
    seats, occupants = _many_seats(5), draw_occupants("ansur2_male:40", seed=3)
    serial = run_design(seats, tmp_path / "serial", floor_psd="EM6", occupants=occupants, executor="serial",
                        progress=False, chunk_size=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40) as cluster, distributed.Client(cluster) as client:
        on_dask = run_design(seats, tmp_path / "dask", floor_psd="EM6", occupants=occupants, progress=False,
                             chunk_size=2, executor=client.get_executor())
    pd.testing.assert_frame_equal(on_dask, serial, check_exact=True)
    assert (tmp_path / "dask" / "occupants.csv").read_bytes() == (tmp_path / "serial" / "occupants.csv").read_bytes()
    assert json.loads((tmp_path / "dask" / "manifest.json").read_text())["execution"]["chunks"] == 3


def test_robust_seat_study_equals_doe_run_with_those_occupants(tmp_path, capsys, monkeypatch):
    """The study's per-cushion statistics are those of `doe run --occupants FILE:N` on its design with its
    occupants' body masses, under its setup (si units, reference subject M5)."""
    from doe.studies import robust_seat
    from doe.studykit.study import StudyOptions

    design, occupants, runs, table = robust_seat.evaluate(StudyOptions(quick=True))
    assert occupants.n == robust_seat.OCCUPANTS_QUICK and len(table) == len(design) * occupants.n
    people = tmp_path / "people.csv"
    occupants.people[["body_mass"]].to_csv(people, index=False, float_format="%.17g")
    sheet = tmp_path / "design.csv"
    design.to_csv(sheet, index=False)
    result = run_main(capsys, monkeypatch, "run", sheet, "--floor-psd", "EM6", "--units", "si", "--subject", "M5",
                      "--occupants", f"{people}:{occupants.n}", "--out", tmp_path / "run", "--no-progress")
    assert result.returncode == 0, result.stderr
    command = pd.read_csv(tmp_path / "run" / "runs.csv")
    for column in (c for c in runs.columns if c.startswith("seat_value_")):
        assert command[column].to_numpy() == pytest.approx(runs[column].to_numpy(), rel=1e-12), column


def test_the_robust_seat_benchmark_runs(tmp_path):
    """benchmarks/bench_robust.py --quick (a smoke test, no timing asserted): it calls the occupant stage as the
    run does, so a change of that interface breaks it here and not only in `make bench`."""
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_robust.py"
    result = subprocess.run([sys.executable, str(script), "--quick"], capture_output=True, text=True, timeout=300,
                            cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    figures = json.loads(result.stdout.strip().splitlines()[-1])
    assert figures["evaluations"] == 5 * 200 and figures["table_rows"] == 10_000 // 200 * 200
