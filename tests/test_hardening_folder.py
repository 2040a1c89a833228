"""Issue 23: an output folder that trusts nothing inside it, and inputs read with a bound.

One test (or a few) per defect of the issue, each built from its reproducer:
a planted manifest or ledger, a linked sub-folder, a second writer, an
endless or blocking input, a rerun failing part-way, a preset name that
climbs out of ``--out``, markup in a name, a person's own
``results/index.html``, ``--force``'s help, JSON nested 100 000 deep or of
the wrong types, a model spec of 20 000 masses, memory running out, a
response whose squares overflow, and CSV cells a spreadsheet would run as
formulas. Inputs that could block or eat memory on a regression run in a
subprocess with a timeout and an address-space limit.
"""

from __future__ import annotations

import fcntl
import html.parser
import json
import os
import resource
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import doe.io
from doe.cli import main
from doe.errors import DoeInputError

SUBPROCESS_LIMIT_BYTES = 3 * 1024 ** 3  # a regression that reads /dev/zero stops here, not at the machine's RAM


def cli(capsys, argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, [line for line in err.splitlines() if line.strip()], out


def doe_subprocess(argv, stdin=None, timeout=120, limit=SUBPROCESS_LIMIT_BYTES, cwd=None):
    """``python -m doe ARGV`` in a child process bounded in time and address space."""
    def bounded():
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    return subprocess.run([sys.executable, "-m", "doe", *map(str, argv)], stdin=stdin, capture_output=True,
                          text=True, timeout=timeout, preexec_fn=bounded, cwd=cwd)


def one_line(result):
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert result.returncode == 2 and len(lines) == 1 and "Traceback" not in result.stderr, result.stderr[-2000:]
    return lines[0]


@pytest.fixture()
def design(tmp_path):
    path = tmp_path / "design.csv"
    pd.DataFrame({"k4_scale": [1.0, 1.5]}).to_csv(path, index=False)
    return path


@pytest.fixture()
def runs(tmp_path):
    path = tmp_path / "runs.csv"
    pd.DataFrame({"a": [-1.0, 1.0, -1.0, 1.0, 0.0], "b": [-1.0, -1.0, 1.0, 1.0, 0.0],
                  "y": [1.0, 2.1, 2.9, 4.2, 2.5]}).to_csv(path, index=False)
    return path


def run_argv(design, out, *extra):
    return ["run", design, "--out", out, "--executor", "serial", "--no-progress", "--grid-points", "25", *extra]


# ----------------------------------------------------------------------------- 1. planted manifest and ledger

@pytest.mark.parametrize("planted", ["manifest", "ledger"])
def test_a_planted_manifest_or_ledger_deletes_nothing_outside_the_folder(tmp_path, capsys, design, planted):
    out = tmp_path / "R"
    assert cli(capsys, run_argv(design, out))[0] == 0
    victims = tmp_path / "victims"
    (victims / "tree").mkdir(parents=True)
    (victims / "a.txt").write_text("a\n")
    (victims / "b.txt").write_text("b\n")
    (victims / "tree" / "c.txt").write_text("c\n")
    (out / "sub").mkdir()
    (out / "sub" / "link.txt").symlink_to(victims / "b.txt")  # a link inside the folder, to a foreign file
    (out / ".git").mkdir()
    (out / ".git" / "config").write_text("hidden\n")
    names = ["../victims/a.txt", str(victims / "b.txt"), "../victims/tree", "sub/../../victims/a.txt",
             "sub/link.txt", ".git/config", "", 7, None]
    record = {"output_owner": "doe run", "files": {str(n): "planted" for n in names}}
    if planted == "ledger":
        record = {"output_owner": "doe run", "kind": doe.io.LEDGER, "files": names, "claims": ["../victims", "/"]}
    (out / (doe.io.MANIFEST if planted == "manifest" else doe.io.LEDGER)).write_text(json.dumps(record))
    code, lines, _ = cli(capsys, run_argv(design, out, "--force"))
    assert code == 0, lines
    for path in (victims / "a.txt", victims / "b.txt", victims / "tree" / "c.txt", out / ".git" / "config"):
        assert path.is_file(), f"{path} was deleted"
    assert (out / "sub" / "link.txt").is_symlink()  # not a regular file: left alone
    manifest = json.loads((out / "manifest.json").read_text())
    assert sorted(manifest["files"]) == ["runs.csv"]


def test_only_a_regular_file_inside_the_folder_is_ever_removed():
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        root, outside = Path(tmp) / "root", Path(tmp) / "outside"
        (root / "d").mkdir(parents=True)
        outside.mkdir()
        (outside / "x.csv").write_text("x")
        (root / "d" / "old.csv").write_text("old")
        (root / "via").symlink_to(outside)
        assert not doe.io._unlink_inside(root, "via/x.csv")  # a link on the way: not followed
        assert (outside / "x.csv").is_file()
        assert doe.io._unlink_inside(root, "d/old.csv") and not (root / "d").exists()  # emptied folder pruned
        assert doe.io.plain_relative("../x") is None and doe.io.plain_relative("/x") is None
        assert doe.io.plain_relative("a/./b") is None and doe.io.plain_relative("a/b.csv") == "a/b.csv"


# ----------------------------------------------------------------------------- 2. linked sub-folders

def test_a_linked_chunks_folder_is_refused_and_its_target_untouched(tmp_path, capsys, design):
    out = tmp_path / "R"
    out.mkdir()
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "chunk-000000.npz").write_bytes(b"someone else's file")
    (foreign / "run.json").write_text('{"run_key": "x"}')
    (out / "chunks").symlink_to(foreign)
    code, lines, _ = cli(capsys, run_argv(design, out))
    assert code == 2 and len(lines) == 1 and "symbolic link" in lines[0]
    assert (foreign / "chunk-000000.npz").read_bytes() == b"someone else's file"
    assert (foreign / "run.json").read_text() == '{"run_key": "x"}'


def test_a_linked_study_folder_is_refused_and_its_target_untouched(tmp_path, capsys):
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "report.pdf").write_bytes(b"%PDF mine")
    root = tmp_path / "results"
    root.mkdir()
    (root / "paper_tables-quick").symlink_to(foreign)
    code, lines, _ = cli(capsys, ["study", "paper_tables", "--quick", "--out", root, "--force"])
    assert code == 2 and len(lines) == 1 and "symbolic link" in lines[0]
    assert sorted(p.name for p in foreign.iterdir()) == ["report.pdf"]
    assert (foreign / "report.pdf").read_bytes() == b"%PDF mine"


def test_a_file_is_never_written_through_a_linked_sub_folder(tmp_path):
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    out = tmp_path / "R"
    out.mkdir()
    (out / "y").symlink_to(foreign)
    folder = doe.io.OutputFolder(out, "doe analyze")
    with pytest.raises(DoeInputError, match="symbolic link"):
        folder.write_text("y/coefficients.csv", "x\n")
    folder.release()
    assert not any(foreign.iterdir())


# ----------------------------------------------------------------------------- 3. one writer at a time

def test_a_second_writer_is_refused_while_the_folder_is_locked(tmp_path, capsys, design):
    out = tmp_path / "R"
    assert cli(capsys, run_argv(design, out))[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    holder = os.open(out / doe.io.LOCK, os.O_RDWR | os.O_CREAT)  # what a running command holds
    try:
        fcntl.flock(holder, fcntl.LOCK_EX)
        os.write(holder, b"4242\n")
        code, lines, _ = cli(capsys, run_argv(design, out, "--restart"))
        assert code == 2 and len(lines) == 1
        assert "being written by another doe command (process 4242)" in lines[0]
        assert {p.name: p.read_bytes() for p in out.iterdir() if p.name != doe.io.LOCK} == before
    finally:
        os.close(holder)
    assert cli(capsys, run_argv(design, out, "--restart"))[0] == 0
    assert sorted(p.name for p in out.iterdir()) == ["manifest.json", "runs.csv"]  # the lock file went too


def test_two_commands_at_once_into_one_folder_one_is_refused(tmp_path, design):
    big = tmp_path / "big.csv"
    pd.DataFrame({"k4_scale": [0.5 + i / 4000 for i in range(4000)]}).to_csv(big, index=False)
    out = tmp_path / "R"
    argv = ["run", big, "--out", out, "--executor", "serial", "--no-progress", "--chunk-size", "50"]
    first = subprocess.Popen([sys.executable, "-m", "doe", *map(str, argv)], stdout=subprocess.DEVNULL,
                             stderr=subprocess.PIPE, text=True)
    try:
        import time

        deadline = time.monotonic() + 60
        while not (out / doe.io.LOCK).exists() and time.monotonic() < deadline and first.poll() is None:
            time.sleep(0.05)
        if first.poll() is not None:
            pytest.skip("the first run finished before the second could start")
        second = doe_subprocess(run_argv(design, out, "--restart"))
        assert "being written by another doe command" in one_line(second)
    finally:
        first.kill()
        first.wait()


# ----------------------------------------------------------------------------- 4. bounded reads

@pytest.mark.parametrize("command", [["run", "-", "--out", "OUT", "--no-progress"],
                                     ["augment", "-", "--center", "1"]])
def test_standard_input_from_dev_zero_is_refused_in_one_line(tmp_path, command):
    argv = [tmp_path / "R" if a == "OUT" else a for a in command]
    with open("/dev/zero", "rb") as zero:
        line = one_line(doe_subprocess(argv, stdin=zero, timeout=60))
    assert "standard input" in line and "character device" in line


def test_a_pipe_past_the_bound_is_refused_as_soon_as_it_passes():
    from doe.inputs import _read_bounded

    pieces = iter([b"x" * 600, b"x" * 600, b"never read"])
    with pytest.raises(DoeInputError, match="standard input: more than 1 kB, larger than a design table"):
        _read_bounded(lambda n: next(pieces)[:n], 1000, "standard input", "design table")


@pytest.mark.parametrize("special", ["fifo", "/dev/zero", "folder"])
@pytest.mark.parametrize("where", ["--moments", "--from", "design"])
def test_a_special_file_as_an_input_is_refused_without_blocking(tmp_path, special, where):
    if special == "fifo":
        path = tmp_path / "pipe.csv"
        os.mkfifo(path)
    elif special == "folder":
        path = tmp_path / "folder.csv"
        path.mkdir()
    else:
        path = Path(special)
    if where == "design":
        argv = ["run", path, "--out", tmp_path / "R", "--no-progress"]
    else:
        argv = ["population", "--n", "5", where, path, "--out", tmp_path / "R"]
    line = one_line(doe_subprocess(argv, timeout=60))
    assert str(path) in line and ("FIFO" in line or "character device" in line or "folder" in line)
    assert not (tmp_path / "R").exists()


def test_an_input_larger_than_its_bound_is_refused_before_it_is_read(tmp_path, capsys, runs, monkeypatch):
    import doe.csvfile

    monkeypatch.setattr(doe.csvfile, "INPUT_TABLE_BYTES", 40)
    code, lines, _ = cli(capsys, ["analyze", runs, "--response", "y", "--factors", "a,b", "--no-figures"])
    assert code == 2 and len(lines) == 1 and "larger than a CSV may be (40 bytes" in lines[0]


# ----------------------------------------------------------------------------- 5. a rerun failing part-way

def test_a_rerun_failing_part_way_leaves_no_old_manifest_over_new_tables(tmp_path, capsys, runs, monkeypatch):
    out = tmp_path / "A"
    argv = ["analyze", runs, "--response", "y", "--factors", "a,b", "--no-figures", "--out", out]
    assert cli(capsys, argv + ["--model", "quadratic"])[0] == 0
    first = json.loads((out / "manifest.json").read_text())
    written = []
    real_write_csv = doe.io.write_csv

    def failing_write_csv(path, frame, *args, **kwargs):
        written.append(Path(path).name)
        if len(written) == 2:
            raise OSError(28, "No space left on device", str(path))
        return real_write_csv(path, frame, *args, **kwargs)

    monkeypatch.setattr(doe.io, "write_csv", failing_write_csv)
    code, lines, _ = cli(capsys, argv + ["--model", "linear"])
    assert code == 2 and "No space left on device" in lines[0]
    assert not (out / "manifest.json").exists()  # unfinished: no manifest vouches for the mixed tables
    assert (out / doe.io.LEDGER).is_file() and not (out / doe.io.LOCK).exists()
    monkeypatch.setattr(doe.io, "write_csv", real_write_csv)
    assert cli(capsys, argv + ["--model", "linear"])[0] == 0
    second = json.loads((out / "manifest.json").read_text())
    stale = set(first["files"]) - set(second["files"])
    assert stale and not any((out / name).exists() for name in stale)  # the quadratic's own tables went
    assert not (out / doe.io.LEDGER).exists()


# ----------------------------------------------------------------------------- 6. names that reach paths

def test_a_preset_name_that_climbs_out_of_the_results_folder_is_refused(tmp_path, capsys):
    preset = tmp_path / "evil.json"
    preset.write_text(json.dumps({"name": "/../../escaped", "axes": "published", "units": "si",
                                  "factors": {"elastic_modulus_Pa": 6.5e6}}))
    root = tmp_path / "deep" / "results"
    code, lines, _ = cli(capsys, ["study", "paper_tables", "--quick", "--preset", preset, "--out", root])
    assert code == 2 and len(lines) == 1 and "cannot be part of a folder name" in lines[0]
    assert not (tmp_path / "escaped-quick").exists() and not (tmp_path / "deep").exists()


@pytest.mark.parametrize("name", ["", ".", "..", "../x", "a/b", "-x", ".hidden", "x" * 101, 'x" onmouseover="a'])
def test_a_name_component_is_checked(name):
    with pytest.raises(DoeInputError, match="cannot be part of a folder name"):
        doe.io.check_name_component(name, "preset name")


# ----------------------------------------------------------------------------- 7. escaped attributes

class _Attributes(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.names = set()
        self.hrefs = []

    def handle_starttag(self, tag, attrs):
        self.names.update(name for name, _ in attrs)
        self.hrefs += [value for name, value in attrs if name in ("href", "src")]


def test_markup_in_a_name_stays_text_in_every_html_page(tmp_path):
    from doe.reporting.html import write_results_index, write_study_pages

    evil = 'x" onmouseover="alert(1)'
    study = tmp_path / f"study-{evil}"
    study.mkdir()
    frame = pd.DataFrame({"a": [1.0]})
    paths = write_study_pages(study, "T", [], frame, [(evil, "caption")], {evil: (frame, "a table")},
                              {f"{evil}.txt": "notes"})
    paths.update({"findings": study / "findings.csv", f"{evil}": study / f"{evil}.csv",
                  "figure": study / f"{evil}.png"})
    frame.to_csv(study / "findings.csv", index=False)
    index = write_results_index(tmp_path, {evil: paths})
    for page in (index, paths["index"], paths[f"{evil}.html"]):
        parser = _Attributes()
        parser.feed(Path(page).read_text())
        assert "onmouseover" not in parser.names, page
        assert all('"' not in value for value in parser.hrefs if not value.startswith("#"))  # links encoded
    parser = _Attributes()
    parser.feed(index.read_text())
    assert "study-x%22%20onmouseover%3D%22alert%281%29/index.html" in parser.hrefs


# ----------------------------------------------------------------------------- 8, 9. reproduce's index, --force

def test_reproduce_keeps_a_persons_own_index_page(tmp_path, capsys):
    root = tmp_path / "results"
    root.mkdir()
    (root / "index.html").write_text("<p>my own page</p>\n")
    code, lines, _ = cli(capsys, ["reproduce", "--quick", "--out", root])
    assert code == 2 and len(lines) == 1 and "index.html there was not written by doe reproduce" in lines[0]
    assert (root / "index.html").read_text() == "<p>my own page</p>\n"
    assert sorted(p.name for p in root.iterdir()) == ["index.html"]  # refused before the first study


def test_reproduce_replaces_its_own_index_page_and_force_replaces_any(tmp_path):
    from doe.reporting.html import INDEX_GENERATOR, check_results_index, write_results_index

    index = write_results_index(tmp_path, {})
    assert f'<meta name="generator" content="{INDEX_GENERATOR}">' in index.read_text()
    check_results_index(tmp_path)  # doe's own page: no refusal
    index.write_text("<p>mine</p>")
    with pytest.raises(DoeInputError):
        check_results_index(tmp_path)
    check_results_index(tmp_path, force=True)


@pytest.mark.parametrize("command", ["run", "population", "sensitivity", "analyze", "study", "reproduce"])
def test_force_help_says_what_force_replaces(capsys, command):
    from doe.cli import build_parser

    text = " ".join(build_parser(command)._subparsers._group_actions[0].choices[command].format_help().split())
    assert "a file of the name of one of its outputs is replaced" in text
    assert "files of other names are left alone" in text


def test_force_replaces_a_same_name_file_and_leaves_the_others_alone(tmp_path, capsys, design):
    out = tmp_path / "R"
    out.mkdir()
    (out / "runs.csv").write_text("mine\n")
    (out / "notes.txt").write_text("mine\n")
    code, lines, _ = cli(capsys, run_argv(design, out))
    assert code == 2 and "--force" in lines[0]
    assert cli(capsys, run_argv(design, out, "--force"))[0] == 0
    assert (out / "notes.txt").read_text() == "mine\n"
    assert (out / "runs.csv").read_text().startswith("k4_scale,")  # replaced, as the help says


# ----------------------------------------------------------------------------- 10. JSON inputs

DEEP = "[" * 100_000 + "]" * 100_000


def test_a_deeply_nested_design_json_beside_the_csv_is_no_traceback(tmp_path, capsys, design):
    design.with_suffix(".json").write_text(DEEP)
    code, lines, _ = cli(capsys, run_argv(design, tmp_path / "R"))
    assert code == 0, lines  # the spec beside the CSV is only a hint: an unreadable one is not used
    code, lines, _ = cli(capsys, run_argv(design, tmp_path / "R2", "--spec", design.with_suffix(".json")))
    assert code == 2 and len(lines) == 1


@pytest.mark.parametrize("record, message", [
    (DEEP, "nested 100000 deep"),
    ({"units": ["si"], "factors": {"elastic_modulus_Pa": 6.5e6}}, "units must be a text, not a list"),
    ({"name": {"a": 1}, "factors": {"elastic_modulus_Pa": 6.5e6}}, "name must be a text, not an object"),
    ({"factors": {"k4_scale": True}}, "factor k4_scale = true is not a number"),
    ({"factors": {"k4_scale": [1]}}, "factor k4_scale = [1] is not a number"),
    ({"factors": {"k4_scale": 1}, "provenance": [1]}, "provenance must be an object, not a list"),
    ('{"factors": {"k4_scale": NaN}}', "NaN is not a JSON number"),
])
def test_a_preset_file_of_wrong_types_is_refused_in_one_line(tmp_path, capsys, record, message):
    preset = tmp_path / "p.json"
    preset.write_text(record if isinstance(record, str) else json.dumps(record))
    code, lines, _ = cli(capsys, ["metrics", "--subject", "M1", "--preset", preset])
    assert code == 2 and len(lines) == 1 and message in lines[0], lines


def _spec(n_masses: int, mass=5.0) -> dict:
    nodes = [{"name": f"m{i}", "mass_kg": mass} for i in range(n_masses)]
    elements = [{"name": f"e{i}", "node_a": f"m{i}", "node_b": f"m{i + 1}" if i + 1 < n_masses else "seat",
                 "stiffness_N_m": 1e5, "damping_N_s_m": 500.0} for i in range(n_masses)]
    return {"name": "chain", "head": "m0", "provenance": {"source": "test", "status": "example"},
            "nodes": nodes, "elements": elements}


@pytest.mark.parametrize("spec, message", [
    (_spec(2, mass=True), "mass_kg must be a number, not true"),
    (_spec(2, mass=[5]), "mass_kg must be a number, not a list"),
    (DEEP, "nested 100000 deep"),
])
def test_a_model_spec_of_wrong_types_is_refused_in_one_line(tmp_path, capsys, spec, message):
    path = tmp_path / "model.json"
    path.write_text(spec if isinstance(spec, str) else json.dumps(spec))
    code, lines, _ = cli(capsys, ["metrics", "--subject", "M1", "--model", path])
    assert code == 2 and len(lines) == 1 and message in lines[0], lines


# ----------------------------------------------------------------------------- 11. a model of 20 000 masses

def test_a_model_spec_of_20000_masses_is_refused_up_front(tmp_path):
    path = tmp_path / "huge.json"
    path.write_text(json.dumps(_spec(20_000)))
    line = one_line(doe_subprocess(["metrics", "--model", path], timeout=60))
    assert "the number of nodes = 20000 is outside 1 to 500 masses" in line


# ----------------------------------------------------------------------------- 13. memory

def test_memory_running_out_is_one_line_and_exit_2(capsys, monkeypatch):
    import doe.cli.params

    def exhausted(args):
        raise MemoryError()

    monkeypatch.setattr(doe.cli.params, "run", exhausted)
    code, lines, _ = cli(capsys, ["params", "--subject", "M1"])
    assert code == 2 and len(lines) == 1 and "out of memory" in lines[0]


def test_under_an_address_space_limit_the_kernels_fall_back_to_numpy(tmp_path):
    # 0.8 GB: numba's compiler cannot start (measured peak 0.84 GB); the numpy backend runs in 0.37 GB.
    result = doe_subprocess(["metrics", "--subject", "M1", "--format", "csv"], limit=int(0.8 * 1024 ** 3),
                            timeout=120, cwd=tmp_path)
    assert result.returncode == 0, result.stderr[-1000:]
    assert result.stdout.count("\n") >= 2 and "M1," in result.stdout
    from doe.response._chain import NUMBA_ADDRESS_SPACE_BYTES

    assert NUMBA_ADDRESS_SPACE_BYTES > 0.84e9  # above the measured peak


# ----------------------------------------------------------------------------- 15. a response of 1e308

def test_a_response_whose_squares_overflow_is_refused(tmp_path, capsys):
    path = tmp_path / "runs.csv"
    pd.DataFrame({"a": [-1.0, 1.0, -1.0, 1.0], "y": [1e308, -1e308, 1e308, 5e307]}).to_csv(path, index=False)
    code, lines, _ = cli(capsys, ["analyze", path, "--response", "y", "--factors", "a", "--no-figures"])
    assert code == 2 and len(lines) == 1 and "overflow" in lines[0] and "data row 1" in lines[0]


# ----------------------------------------------------------------------------- 16. CSV formula injection

def test_text_cells_a_spreadsheet_would_run_are_prefixed_in_csv_and_kept_in_parquet(tmp_path):
    from doe.csvtext import csv_text

    frame = pd.DataFrame({"level": ["=1+2", "+SUM(A1)", "-2+3", "@cmd", "plain", "-1", "+2.5e3", "\tx"],
                          "x": [-1.5, -1.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0]})
    expected = ["'=1+2", "'+SUM(A1)", "'-2+3", "'@cmd", "plain", "-1", "+2.5e3", "'\tx"]
    for path in (doe.io.write_csv(tmp_path / "t.csv", frame),
                 doe.io.write_frames(tmp_path / "f.csv", [frame.iloc[:4], frame.iloc[4:]])):
        back = pd.read_csv(path, dtype={"level": str}, keep_default_na=False)
        assert back["level"].tolist() == expected
        assert back["x"].tolist() == frame["x"].tolist()  # numbers stay numbers, negative ones too
    text = csv_text(frame)
    assert text.splitlines()[1] == "'=1+2,-1.5"
    assert frame["level"][0] == "=1+2"  # the caller's frame is not changed
    if doe.io.parquet_available():
        doe.io.write_parquet(tmp_path / "t.parquet", frame)
        assert pd.read_parquet(tmp_path / "t.parquet")["level"].tolist() == frame["level"].tolist()


def test_a_table_doe_wrote_reads_back_to_the_values_it_held(tmp_path):
    """The guard's ``'`` is taken off again where doe reads a CSV (the design, runs and table readers all go
    through read_csv_checked), and a text that began with ``'`` before a formula keeps it."""
    from doe.csvfile import read_csv_checked

    levels = ["=1+2", "+SUM(A1)", "'=quoted", "''@twice", "plain", "'plain", "-1"]
    frame = pd.DataFrame({"level": levels, "x": np.arange(7.0)})
    many = "'" * 5000 + "=x"  # many apostrophes: no recursion through them
    assert doe.io.neutralize_formulas(pd.DataFrame({"c": [many]}))["c"][0] == "'" + many
    path = doe.io.write_csv(tmp_path / "t.csv", frame)
    written = pd.read_csv(path, dtype={"level": str}, keep_default_na=False)["level"].tolist()
    assert written == ["'=1+2", "'+SUM(A1)", "''=quoted", "'" + "''@twice", "plain", "'plain", "-1"]
    back = read_csv_checked(path, str(path), dtype={"level": str}, keep_default_na=False)
    assert back["level"].tolist() == levels and back["x"].tolist() == frame["x"].tolist()


# ----------------------------------------------------------------------------- the README's examples, SECURITY.md

ROOT = Path(__file__).resolve().parents[1]


def test_the_readme_examples_of_the_trusting_nothing_section_are_the_real_output(tmp_path):
    import re

    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("### What an output folder trusts: nothing"):]
    block = re.search(r"```sh\n(.*?)```", section, flags=re.S).group(1).strip().splitlines()
    doe_bin = str(Path(sys.executable).with_name("doe"))
    for command, printed in zip(block[0::2], block[1::2]):
        assert command.startswith("$ doe ")
        result = subprocess.run(["bash", "-c", doe_bin + command[len("$ doe"):]], capture_output=True, text=True,
                                cwd=tmp_path, timeout=60,
                                preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_AS, (SUBPROCESS_LIMIT_BYTES,) * 2))
        assert result.returncode == 2 and result.stderr.strip() == printed, (command, result.stderr)
    assert not (tmp_path / "results").exists()


def test_security_md_says_what_is_trusted_locked_checked_and_how_to_report():
    text = " ".join((ROOT / "SECURITY.md").read_text().split())
    for topic in ("## An output folder trusts nothing inside it", "## What is locked", "## How names are checked",
                  "## How to report a problem", "O_NOFOLLOW", "fcntl.flock", ".doe-lock"):
        assert topic in text, topic
    assert "is being written by another doe command (process 4242)" in text  # the message the lock test checks
    assert "(SECURITY.md)" in (ROOT / "README.md").read_text()
