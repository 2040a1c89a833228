"""Report builder: CSVs, PDF pages, atomic writes; the analysis report."""

import re

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from doe.analysis import analyze
from doe.errors import DoeInputError
from doe.reporting.analysis_report import analysis_report, write_analysis_report
from doe.reporting.layout import MIN_PT, TABLE_PT, chars_per_line, print_cell, table_layout
from doe.reporting.report import Report
from pypdf import PdfReader


def pdf_pages(path) -> int:
    return len(re.findall(rb"/Type\s*/Page\b", path.read_bytes()))


def small_figure(title: str) -> Figure:
    figure = Figure(figsize=(4, 3))
    figure.add_subplot().plot([0, 1], [1, 0])
    figure.axes[0].set_title(title)
    return figure


def test_report_pages_and_tables(tmp_path):
    long = pd.DataFrame({"run": np.arange(150), "value": np.linspace(0, 1, 150)})
    report = Report("A study", manifest={"study": "x", "options": {"quick": True}}, presets="Table 7; paper units",
                    question="Does it work?", validation="not validated")
    report.set_findings(pd.DataFrame({"finding": ["y rises with x"], "verdict": ["holds"], "number": ["3 of 3"]}))
    report.add_text("Design", "A 2^3 factorial.\n\nEight runs.")
    report.add_table("runs", long, "every run", max_pdf_rows=None)
    report.add_table("summary", pd.DataFrame({"S": [1.5], "R-sq": [np.nan]}), "model summary")
    report.add_figure(small_figure("one"), "first figure").add_figure(small_figure("two"), name="figure-two")
    # Page 1 (title, question, presets, validation, findings), text, three pages of 150 runs (70 lines of 8 pt
    # a page), summary, two figures, and the appendix: the run's fields, then the options.
    assert report.page_count == 10
    assert report.outline == [("text", "Design"), ("table", "runs"), ("table", "summary"),
                              ("figure", "first figure"), ("figure", "")]
    paths = report.write(tmp_path / "out")
    assert {"report", "index", "findings", "runs", "summary", "runs.html", "summary.html", "figure-01-first-figure",
            "figure-01-first-figure.svg", "figure-two", "figure-two.svg"} == set(paths)
    assert pdf_pages(paths["report"]) == 10
    pd.testing.assert_frame_equal(pd.read_csv(paths["runs"]), long)
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "figure-01-first-figure.png", "figure-01-first-figure.svg", "figure-two.png", "figure-two.svg",
        "findings.csv", "index.html", "report.pdf", "runs.csv", "runs.html", "summary.csv", "summary.html"]
    first = PdfReader(paths["report"]).pages[0].extract_text()
    for words in ("Question: Does it work?", "Validation: not validated", "Findings", "y rises with x", "holds"):
        assert words in first
    appendix = PdfReader(paths["report"]).pages[-1].extract_text()
    assert "quick" in appendix and "options.quick" not in appendix  # a table, not key.sub: value lines


def test_validation_status_may_be_a_callable_and_is_optional():
    assert Report("x", validation=lambda: "ISO 5982: within range").validation_status() == "ISO 5982: within range"
    assert Report("x").validation_status() is None


def test_wide_tables_turn_landscape_then_split_by_columns_repeating_the_key():
    narrow = table_layout(pd.DataFrame({"a": [1.0], "b": ["x"]}))
    assert (narrow.landscape, narrow.size, len(narrow.parts)) == (False, TABLE_PT, 1)
    wide = pd.DataFrame({"subject": ["M1", "M2"], **{f"metric_number_{i:02d}": [1.0, 2.0] for i in range(30)}})
    layout = table_layout(wide, key_columns=["subject"])
    assert layout.landscape and layout.size == MIN_PT and len(layout.parts) >= 2
    limit = chars_per_line(MIN_PT, landscape=True)
    for part in layout.parts:
        assert part.header.startswith("subject")  # the key column is repeated in every group
        assert max(len(line) for row in part.rows for line in row + [part.header]) <= limit
    shown = [c for part in layout.parts for c in part.header.split()[1:]]
    assert shown == list(wide.columns[1:])  # every column printed once, in order


def test_numbers_are_rounded_for_print_and_text_wraps():
    assert [print_cell(v) for v in (1.23456789, 100721.0, 2.0, np.nan, 1.2e-7, "M1", True)] == [
        "1.235", "1.007e+05", "2", "", "1.2e-07", "M1", "True"]
    long_text = "word " * 30
    layout = table_layout(pd.DataFrame({"claim": [long_text], "x": [1.0]}))
    assert len(layout.parts[0].rows[0]) > 1  # the long cell wraps over several lines of its row


def test_long_manifest_continues_on_more_pages(tmp_path):
    manifest = {"options": {f"key{i}": "value" for i in range(150)}}
    report = Report("Long", manifest)
    assert report.page_count == 4  # the title page, then 150 options at 8 pt, 70 lines a page: three pages
    assert pdf_pages(report.write(tmp_path)["report"]) == 4
    assert Report("Empty").page_count == 1


def test_table_names_are_checked():
    report = Report("x")
    report.add_table("anova", pd.DataFrame({"a": [1]}))
    with pytest.raises(DoeInputError, match="already has a table"):
        report.add_table("anova", pd.DataFrame({"a": [1]}))
    with pytest.raises(DoeInputError, match="plain file name"):
        report.add_table("../escape", pd.DataFrame({"a": [1]}))


def test_a_failed_write_keeps_the_previous_report(tmp_path):
    Report("first").write(tmp_path)
    before = (tmp_path / "report.pdf").read_bytes()
    broken = small_figure("broken")

    def fail(*args, **kwargs):
        raise RuntimeError("disk full")

    broken.savefig = fail
    with pytest.raises(RuntimeError, match="disk full"):
        Report("second").add_figure(broken).write(tmp_path)
    assert (tmp_path / "report.pdf").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["index.html", "report.pdf"]  # no temporary file left


def replicated_surface(replicate: int, simulated: bool = False):
    rows = [(a, b) for a in (-1, 0, 1) for b in (-1, 0, 1) for _ in range(replicate)]
    frame = pd.DataFrame(rows, columns=["mass", "k4"])
    noise = np.random.default_rng(5).normal(0, 0.05, len(frame))
    frame["peak"] = 2 + frame["mass"] - 0.5 * frame["k4"] ** 2 + 0.3 * frame["mass"] * frame["k4"] + noise
    return analyze(frame, "peak", ["mass", "k4"], "quadratic", simulated=simulated)


def test_analysis_report_leads_with_anova_or_with_effect_sizes(tmp_path):
    with_pure_error = analysis_report(replicated_surface(2), figures=False)
    tables = [name for kind, name in with_pure_error.outline if kind == "table"]
    assert tables[:3] == ["anova", "summary", "coefficients"]
    assert {"stationary", "canonical", "equation", "factors", "effects"} <= set(tables)
    simulated = analysis_report(replicated_surface(1, simulated=True), figures=False)
    assert [name for kind, name in simulated.outline if kind == "table"][0] == "effects"


def test_write_analysis_report(tmp_path):
    analysis = replicated_surface(2)
    paths = write_analysis_report(analysis, tmp_path, manifest={"command": "test"})
    for name in ("coefficients", "anova", "summary", "stationary", "equation", "factors"):
        assert paths[name] == tmp_path / f"{name}.csv" and paths[name].exists()
    text = paths["equation_text"].read_text()
    assert text.startswith("Regression equation in uncoded units (peak)")
    assert "A = mass (coded -1 at -1, +1 at 1)" in text and "peak = " in text
    figures = [heading for kind, heading in analysis_report(analysis).outline if kind == "figure"]
    assert figures[:3] == ["Pareto chart of the effects", "Normal plot of the effects",
                           "Half-normal plot of the effects"]
    assert "Residual plots" in figures and figures[-3] == "Surface plot of the same"
    # Last, the design (pair plot, correlations of the factor columns): the other figures keep their numbers.
    assert [heading.split(":")[0] for heading in figures[-2:]] == ["Design", "Design"]
    assert {"figure-design-pairs", "figure-design-correlations", "figure-01-pareto-chart-of-the-effects"} <= set(paths)
    assert pdf_pages(paths["report"]) == analysis_report(analysis, manifest={"command": "test"}).page_count


def test_raw_tables_go_to_csv_and_html_with_a_line_in_the_pdf(tmp_path):
    frame = pd.DataFrame({"row": np.arange(1000)})
    report = (Report("x").add_table("curves", frame, "raw curves").add_table("short", frame.head(40))
              .add_table("everything", frame.head(90), max_pdf_rows=None))
    # short: 40 rows, one page; everything: 90 rows asked in full, 84 rows a page; curves (1000 rows, more than
    # RAW_TABLE_ROWS): one page saying where the raw tables are.
    assert report.page_count == 1 + 1 + 2 + 1
    paths = report.write(tmp_path)
    assert len(pd.read_csv(paths["curves"])) == 1000 and pdf_pages(paths["report"]) == 5
    assert (tmp_path / "curves.html").exists()
    text = " ".join(" ".join(page.extract_text() for page in PdfReader(paths["report"]).pages).split())
    assert "curves.csv and curves.html (1000 rows): raw curves" in text


def test_page_one_has_the_conclusion_above_the_findings_with_counted_verdicts(tmp_path):
    from doe.studykit.findings import claim_findings, conclusion, result_findings

    claims = pd.DataFrame({"section": ["3.1", "3.2"], "claim": ["STHT rises with K4", "AM falls with mass"],
                           "metric": ["peak_stht", "peak_am_kg"], "basis": ["peak", "peak"], "band_hz": ["", ""],
                           "verdict": ["holds", "mixed"], "holds": [9, 4], "comparisons": [9, 9], "evidence": ["", ""]})
    findings = pd.concat([claim_findings(claims), result_findings([("fit", "R-sq of the quadratic", "98.2 %")])],
                         ignore_index=True)
    assert list(findings["verdict (paper)"]) == ["holds (9 of 9)", "mixed (4 of 9)", ""]  # no "result" verdict
    text = conclusion(findings)
    assert text == ("Of the 2 claims of the paper tested here, 1 holds, 0 do not and 1 is mixed under the paper "
                    "preset. 1 result below: R-sq of the quadratic: 98.2 %.")
    report = Report("x").set_findings(findings, conclusion=text)
    paths = report.write(tmp_path)
    first = " ".join(PdfReader(paths["report"]).pages[0].extract_text().split())
    assert first.index("Conclusion: Of the 2 claims") < first.index("Findings")


def test_session_columns_print_as_the_session_prints_them():
    layout = table_layout(pd.DataFrame({"Source": ["A", "B"], "P-Value": [0.00001, 0.0135],
                                        "Contribution": [81.5612, 2.0]}))
    text = "\n".join(line for part in layout.parts for row in part.rows for line in row)
    assert "0.000" in text and "0.013" in text and "81.56%" in text and "2.00%" in text


def test_large_tick_labels_in_engineering_notation_and_the_caption_below_the_axis_label():
    from doe.reporting.report import _lowest_drawn, engineering_ticks

    figure = Figure(figsize=(4, 3))
    ax = figure.add_subplot()
    ax.plot([40_000, 200_000], [0, 1])
    ax.set_xlabel("seat stiffness, N/m")
    engineering_ticks(figure)
    figure.canvas.draw() if hasattr(figure.canvas, "draw") else None
    labels = [t.get_text() for t in ax.get_xticklabels() if t.get_text()]
    assert "100 k" in labels and all(not label.endswith("000") for label in labels)
    assert _lowest_drawn(figure) < ax.get_position().y0  # the x label is below the axes: the caption goes lower


def test_a_report_alone_links_up_only_to_an_index_that_is_written(tmp_path):
    alone = Report("x").write(tmp_path / "alone")
    assert "../index.html" not in alone["index"].read_text()
    within = Report("x").write(tmp_path / "within", up=("../index.html", "All studies"))
    assert '<a href="../index.html">All studies</a>' in within["index"].read_text()


def test_a_table_of_many_pages_goes_to_csv_and_html(tmp_path):
    words = "a claim of the paper in many words that wrap over several lines of a narrow column " * 3
    frame = pd.DataFrame({f"text {i}": [words] * 30 for i in range(4)})
    report = Report("x").add_table("wordy", frame, "long texts")
    assert report.page_count == 1 + 1  # page 1 and the page saying where the table is
