"""`doe analyze`: outputs, folders per response, goals, the doe-run manifest, and bad input."""

import hashlib
import json
import re

import numpy as np
import pandas as pd
import pytest

from doe.analysis import ANOVA_COLUMNS, COEFFICIENT_COLUMNS, SUMMARY_COLUMNS
from doe.analysis.model import NOTE_SIMULATED
from doe.cli import main

from conftest import assert_clean_error, run_cli
from test_analysis_surface import CCD


@pytest.fixture
def ccd_csv(tmp_path):
    path = tmp_path / "ccd.csv"
    # A second response, linear plus a little noise, to optimize jointly with the yield.
    noise = np.random.default_rng(2).normal(0, 0.01, len(CCD))
    CCD.assign(rate=CCD["time"] / 10 + 0.01 * (CCD["temperature"] - 175) + noise).to_csv(path, index=False)
    return path


def analyze_cli(capsys, *args):
    code = main(["analyze", *map(str, args)])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_one_response_writes_every_table(ccd_csv, tmp_path, capsys):
    out = tmp_path / "out"
    code, stdout, stderr = analyze_cli(capsys, ccd_csv, "--response", "yield", "--factors", "time,temperature",
                                       "--factor", "time=80:90", "--factor", "temperature=170:180", "--out", out)
    assert code == 0
    assert stdout.splitlines()[0] == "Regression Analysis: yield versus time, temperature"
    assert stderr.splitlines()[0] == f"yield: {out / 'report.pdf'}"
    assert (out / "session.txt").read_text() == stdout
    for name in ("coefficients.csv", "anova.csv", "summary.csv", "equation.txt", "report.pdf", "stationary.csv"):
        assert (out / name).exists(), name
    assert list(pd.read_csv(out / "coefficients.csv").columns) == COEFFICIENT_COLUMNS
    assert list(pd.read_csv(out / "anova.csv").columns) == ANOVA_COLUMNS
    assert list(pd.read_csv(out / "summary.csv").columns) == SUMMARY_COLUMNS
    stationary = pd.read_csv(out / "stationary.csv").iloc[0]
    assert stationary["time"] == pytest.approx(86.95, abs=0.005) and stationary["Type"] == "maximum"
    assert "yield = -1430.5" in (out / "equation.txt").read_text()
    assert len(re.findall(rb"/Type\s*/Page\b", (out / "report.pdf").read_bytes())) > 10  # tables and figures
    factors = pd.read_csv(out / "factors.csv")
    assert list(factors["Letter"]) == ["A", "B"] and list(factors["Factor"]) == ["time", "temperature"]


def test_several_responses_goals_and_reduction(ccd_csv, tmp_path, capsys):
    out = tmp_path / "out"
    code, stdout, stderr = analyze_cli(capsys, ccd_csv, "--response", "yield", "--response", "rate",
                                  "--factors", "time,temperature", "--model", "quadratic", "--reduce", "0.05",
                                  "--goal", "yield=max:70:85:", "--goal", "rate=target:8:8.6:9",
                                  "--no-figures", "--out", out)
    assert code == 0, stdout
    assert (out / "yield" / "anova.csv").exists() and (out / "rate" / "anova.csv").exists()
    # rate is linear: the reduction drops every square and the interaction, so no stationary point.
    removed = pd.read_csv(out / "rate" / "elimination.csv")["Removed"]
    assert set(removed) == {"time*time", "temperature*temperature", "time*temperature"}
    assert not (out / "rate" / "stationary.csv").exists() and (out / "yield" / "stationary.csv").exists()
    optimum = pd.read_csv(out / "optimum.csv")
    assert list(optimum.columns) == ["time", "temperature", "yield", "yield desirability", "rate",
                                     "rate desirability", "Composite desirability"]
    assert optimum["rate desirability"].iloc[0] == pytest.approx(1.0, abs=1e-6)
    assert "optimum:" in stderr and "Response Optimization: yield (maximize), rate (target)" in stdout


def test_doe_run_manifest_marks_runs_as_simulated(tmp_path, capsys):
    runs = tmp_path / "runs.csv"
    frame = pd.DataFrame([(m, k) for m in (50, 65, 80) for k in (0.5, 1.0, 1.5)], columns=["body_mass", "k4_scale"])
    frame["peak_stht"] = 1 + 0.01 * frame["body_mass"] + 0.4 * frame["k4_scale"] ** 2
    frame.to_csv(runs, index=False)
    manifest = {"command": "doe run", "model_presets": "published axes; paper units",
                "results": {"file": "runs.csv", "sha256": hashlib.sha256(runs.read_bytes()).hexdigest()},
                "design": {"spec": {"factors": [{"name": "body_mass", "kind": "continuous", "low": 40, "high": 90},
                                                {"name": "k4_scale", "kind": "continuous", "low": 0.5, "high": 1.5}]}}}
    (tmp_path / "manifest.json").write_text(json.dumps(manifest))
    code, stdout, _ = analyze_cli(capsys, runs, "--response", "peak_stht", "--factors", "body_mass,k4_scale",
                                  "--no-figures", "--out", tmp_path / "out")
    assert code == 0
    assert NOTE_SIMULATED in (tmp_path / "out" / "equation.txt").read_text()
    assert "Notes" in stdout and NOTE_SIMULATED[:40] in stdout.replace("\n", " ")
    factors = pd.read_csv(tmp_path / "out" / "factors.csv").set_index("Factor")
    assert (factors.loc["body_mass", "Low"], factors.loc["body_mass", "High"]) == (40, 90)  # the design's range
    # A manifest of another file says nothing about this one.
    frame.assign(peak_stht=frame["peak_stht"] + np.linspace(0, 0.1, len(frame))).to_csv(runs, index=False)
    code, stdout, _ = analyze_cli(capsys, runs, "--response", "peak_stht", "--factors", "body_mass,k4_scale",
                                  "--no-figures", "--out", tmp_path / "stale")
    assert code == 0 and NOTE_SIMULATED not in (tmp_path / "stale" / "equation.txt").read_text()


@pytest.mark.parametrize("arguments, message", [
    (["--response", "nope", "--factors", "time,temperature"], "response column 'nope' is not in the data"),
    (["--response", "yield", "--factors", "time,temp"], "factor column 'temp' is not in the data"),
    (["--response", "yield", "--factors", "time,temperature", "--model", "cubic"], "unknown model 'cubic'"),
    (["--response", "yield", "--factors", "time,temperature", "--factor", "time=90"], "NAME=LOW:HIGH"),
    (["--response", "yield", "--factors", "time,temperature", "--goal", "yield=best"], "use min, max, target or range"),
    (["--response", "yield", "--response", "label", "--factors", "time,temperature"], "'label' is not numeric"),
])
def test_bad_input_exits_2_and_writes_nothing(ccd_csv, tmp_path, capsys, arguments, message):
    CCD.assign(label="x").to_csv(ccd_csv, index=False)
    code, _, stderr = analyze_cli(capsys, ccd_csv, *arguments, "--out", tmp_path / "out")
    assert code == 2
    assert stderr.startswith("doe analyze: error: ") and message in stderr and len(stderr.splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_few_runs_and_malformed_csv(tmp_path, capsys):
    few = tmp_path / "few.csv"
    CCD.head(4).to_csv(few, index=False)
    code, stdout, _ = analyze_cli(capsys, few, "--response", "yield", "--factors", "time,temperature")
    # The 2^2 corners cannot estimate the squares: they are removed as Minitab removes them, and said so.
    assert code == 0 and "time*time, temperature*temperature" in stdout.replace("\n", " ")
    ragged = tmp_path / "ragged.csv"
    ragged.write_text("time,temperature,yield\n80,170,76.5\n80,180,77.0,1\n")
    result = run_cli("analyze", ragged, "--response", "yield", "--factors", "time,temperature",
                     "--out", tmp_path / "out")
    assert_clean_error(result, "malformed CSV", "ragged.csv")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("option, value", [("--alpha", "1e-300"), ("--alpha", "1"), ("--reduce", "0"),
                                           ("--alpha-enter", "nan")])
def test_a_significance_level_outside_its_bound_is_one_line(tmp_path, option, value):
    """--alpha 1e-300 made 1 - alpha/2 round to 1: infinite confidence limits and a JSON error after the
    analysis; every significance level is now checked against doe.limits.SIGNIFICANCE first."""
    runs = tmp_path / "runs.csv"
    pd.DataFrame({"a": [1.0, 2.0, 3.0, 4.0, 5.0], "y": [1.0, 2.2, 2.9, 4.1, 5.2]}).to_csv(runs, index=False)
    result = run_cli("analyze", runs, "--response", "y", "--factors", "a", "--model", "linear", option, value,
                     "--out", tmp_path / "out")
    assert_clean_error(result, option, value)
    assert not (tmp_path / "out").exists()
