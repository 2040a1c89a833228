"""Shared test helpers: the paper's printed tables as reference data, and a CLI runner."""

from __future__ import annotations

import os
import subprocess
import sys
from importlib import resources

import matplotlib
import pandas as pd
import pytest
from hypothesis import settings

matplotlib.use("Agg")

# In CI the property tests draw the same examples every run (a failure there is then always
# reproducible); locally they explore new ones. Any failure prints the example that caused it.
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")


@pytest.fixture(autouse=True)
def _spec_store(tmp_path_factory, monkeypatch):
    """Piped design specifications go to a temporary store, not the user's ~/.cache (doe.experiment.specstore)."""
    monkeypatch.setenv("DOE_SPEC_STORE", str(tmp_path_factory.getbasetemp() / "spec-store"))


def pytest_collection_modifyitems(config, items):
    """Under ``pytest -n`` (pytest-xdist, ``--dist loadgroup``), every test that reads the one quick reproduce
    runs in one worker, so that the session fixture :func:`quick_results` is built once, not once per worker."""
    for item in items:
        if "quick_results" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.xdist_group("quick_results"))


def pytest_configure(config):
    config.addinivalue_line("markers", "fuzz: the bounded CLI fuzz test (tests/test_cli_fuzz.py); "
                                       "DOE_FUZZ_EXAMPLES=10 explores ten times as many examples")
    config.addinivalue_line("markers", "slow: a test of many seconds that the suite still runs "
                                       "(tests/test_readme.py, SLOW_BLOCKS)")


@pytest.fixture(scope="session")
def paper_tables_8_13() -> pd.DataFrame:
    """Tables 8-13 as printed in the paper, one row per subject and segment."""
    with resources.files("doe.data").joinpath("paper_tables_8_13.csv").open() as handle:
        return pd.read_csv(handle)


def run_cli(*args, input_text=None, cwd=None):
    """Run ``python -m doe ARGS`` in a subprocess; returns CompletedProcess with text output."""
    env = dict(os.environ, PYTHONWARNINGS="ignore", MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "doe", *map(str, args)], capture_output=True, text=True,
                          input=input_text, cwd=cwd, env=env, timeout=600)


def assert_clean_error(result, *fragments):
    """Exit 2, one line on stderr naming every fragment, no traceback."""
    assert result.returncode == 2, (result.returncode, result.stderr)
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])


class CliResult:
    """Exit status and captured output of an in-process ``doe`` call."""

    def __init__(self, returncode, stdout, stderr):
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


def run_main(capsys, monkeypatch, *args, stdin: str | None = None) -> CliResult:
    """``doe ARGS`` in this process (no interpreter start-up), ``stdin`` as standard input for ``-``."""
    import io

    from doe.cli import main

    if stdin is not None:
        monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(stdin.encode())))
    try:
        code = main([str(a) for a in args])
    except SystemExit as exc:
        code = exc.code
    captured = capsys.readouterr()
    return CliResult(code, captured.out, captured.err)


@pytest.fixture(scope="session")
def quick_results(tmp_path_factory):
    """One quick ``reproduce`` per test session, shared by every test that reads study outputs.

    Returns a namespace: ``root`` (the results folder) and ``written`` (``{study: paths}``).
    """
    import io
    from types import SimpleNamespace

    from doe.studykit.study import StudyOptions, reproduce

    root = tmp_path_factory.mktemp("results")
    written = reproduce(StudyOptions(out_root=root, quick=True), log=io.StringIO())
    return SimpleNamespace(root=root, written=written)
