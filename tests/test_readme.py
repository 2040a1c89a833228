"""Every code block of README.md runs as written, and prints what the README shows.

How a block is read (the conventions a README example follows to be checked):

- **Which blocks run.** ```python / ```py blocks run as a script with this venv's python; ```sh / ```bash /
  ```console / ```shell blocks run in bash with this venv's ``doe`` first on PATH; a ```text or untyped
  block runs as a shell transcript only when its first line is a ``$ `` command (other text, JSON and
  diagram blocks are data, not code; the JSON spec is compared with the shipped file below).
- **Where.** Each block runs in a fresh temporary folder. Blocks of one README section run in order in the
  same folder, so a later block finds what an earlier one wrote (the seat designer's ``floor.csv``);
  ``SECTION_STARTS_FROM`` names a section that starts from another section's folder (the analysis examples
  read ``results/mystudy`` of the pipeline example).
- **Transcripts.** In a shell block with ``$ `` lines, each ``$ `` line (with its ``\\`` continuation lines)
  is a command and the lines up to the next ``$ `` are what it prints: standard output and standard error
  together, as a terminal shows them (Python unbuffered, so in the order the program writes them). A block
  without ``$ `` lines is a list of commands: each must exit 0, its output is not compared.
- **Exit status.** A command must exit 0, unless what it prints is a ``doe ...: error:`` line: then 2.
- **Comparing.** Only trailing spaces and trailing blank lines are normalised; numbers are compared as
  printed (the README prints no timing), except a number printed to full precision (15 or more significant
  digits, as a CSV of float64 values prints it): its last digits are round-off, which differs between
  machines and kernels (numba, BLAS), so it matches within a relative 1e-12. A line ``...`` (indented or not) stands for any number of lines
  (rows left out of a long table); ``...`` inside a line stands for any text in that line.
- **Python output.** A Python line ``EXPRESSION  # -> TEXT`` checks that ``str(EXPRESSION)`` is ``TEXT``;
  other notebook-style expression lines are evaluated and not compared.
- **Not run.** ``SKIPPED_COMMANDS`` lists the commands that are not re-run, each with its reason
  (installation, the whole test suite and benchmarks, the five-minute ``doe reproduce``, a Dask scheduler,
  a synopsis of options); a block whose commands are all skipped is reported as skipped with those reasons.
- **Slow.** ``SLOW_BLOCKS`` are marked ``slow`` (the 10^5-person populations, the Sobol study): the suite runs
  them; ``-m "not slow"`` leaves them out for a quick check.

Each block is one test case, its id the section's heading and the block's number in that section, so a
failure names the block (and the message gives its line in README.md).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README_PATH = ROOT / "README.md"
README = README_PATH.read_text()
VENV_BIN = Path(sys.executable).parent  # the venv the suite runs in: its python and its `doe`

SHELL_LANGUAGES = {"sh", "bash", "console", "shell"}
PYTHON_LANGUAGES = {"python", "py"}
TRANSCRIPT_LANGUAGES = {"text", ""}  # run only when they start with a `$ ` command

SKIPPED_COMMANDS = [
    (r"^make (reproduce|test|bench)\b", "a `make` front door: installs .venv and runs every study, this suite "
                                        "or the benchmarks"),
    (r"^pip install\b", "installation"),
    (r"^doe reproduce$", "every study at full size, about five minutes on 2 cores; the suite runs "
                         "`reproduce --quick` once (tests/conftest.py, quick_results)"),
    (r"^doe population --n 1000000 ", "10^6 persons, about a minute of CPU on 2 cores (most of it writing the "
                                       "per-person table); the 10^5-person examples of the section run the same path"),
    (r"--scheduler tcp://", "needs a running Dask scheduler; tests/test_run.py runs a design on a LocalCluster"),
    (r"^python benchmarks/", "a benchmark: it measures, and is never asserted"),
    (r"\|FILE\b|\[--", "a synopsis of the options (NAME|FILE alternatives, [optional] parts), not a command"),
]

# A section whose first block starts in the folder another section's blocks left behind.
SECTION_STARTS_FROM = {
    "Analysing experiments: `doe analyze`": "Running a design, in a shell pipeline",
}

# Files a section's example assumes the reader has, copied into its folder first: {section: {name: source}}.
READER_FILES = {
    "Worked example": {"my_subjects.csv": "doe/data/paper_table2.csv"},  # "Your own subjects: a CSV with the columns of"
}

# Blocks that take most of this file's time (the suite runs them all the same; `-m "not slow"` leaves them out).
SLOW_BLOCKS = {
    "sensitivity-and-population-studies-1": "a Sobol study of 5120 model runs and a Morris study",
    "sensitivity-and-population-studies-3": "10^5 persons",
    "sensitivity-and-population-studies-5": "10^5 persons from the ANSUR II moments",
    "sensitivity-and-population-studies-6": "10^5 persons with tissue variability",
}

TIMEOUT_S = 600


@dataclass(frozen=True)
class Block:
    section: str  # the heading above the block
    number: int  # 1, 2, ... within its section
    line: int  # README line of the opening fence
    language: str
    text: str

    @property
    def runs(self) -> bool:
        if self.language in PYTHON_LANGUAGES or self.language in SHELL_LANGUAGES:
            return True
        return self.language in TRANSCRIPT_LANGUAGES and self.text.lstrip().startswith("$ ")

    @property
    def id(self) -> str:
        slug = re.sub(r"[^a-z0-9]+", "-", self.section.lower()).strip("-")
        return f"{slug}-{self.number}"


def readme_blocks(text: str = README) -> list[Block]:
    """Every fenced block of the README with the heading it stands under."""
    blocks, section, numbers = [], "", {}
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("```"):
            language, start, body = line[3:].strip(), i + 1, []
            i += 1
            while not lines[i].startswith("```"):
                body.append(lines[i])
                i += 1
            numbers[section] = numbers.get(section, 0) + 1
            blocks.append(Block(section, numbers[section], start, language, "\n".join(body) + "\n"))
        elif line.startswith("#"):
            section = line.lstrip("#").strip()
        i += 1
    return blocks


BLOCKS = readme_blocks()
RUN_BLOCKS = [block for block in BLOCKS if block.runs]


@dataclass
class Command:
    text: str  # as bash reads it, continuation lines included
    expected: list[str] | None  # the printed lines, or None when the README prints none


def shell_commands(block: Block) -> list[Command]:
    """The commands of a shell block, each with what the README shows it printing."""
    lines = block.text.rstrip("\n").splitlines()
    transcript = any(line.startswith("$ ") for line in lines)
    commands: list[Command] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        if transcript and not line.startswith("$ "):
            raise AssertionError(f"README.md line {block.line + i + 1}: output before any `$ ` command")
        if not transcript and (not line.strip() or line.lstrip().startswith("#")):
            i += 1
            continue
        command = [line[2:] if transcript else line]
        while command[-1].rstrip().endswith("\\"):
            i += 1
            command.append(lines[i])
        i += 1
        expected = None
        if transcript:
            expected = []
            while i < len(lines) and not lines[i].startswith("$ "):
                expected.append(lines[i])
                i += 1
        commands.append(Command("\n".join(command), expected))
    return commands


def skip_reason(command: str) -> str | None:
    first = " ".join(command.replace("\\\n", " ").split())
    first = first.split(" #")[0].strip()
    for pattern, reason in SKIPPED_COMMANDS:
        if re.search(pattern, first):
            return reason
    return None


def _normalise(lines: list[str]) -> list[str]:
    lines = [line.rstrip() for line in lines]
    while lines and not lines[-1]:
        lines.pop()
    return lines


def _line_pattern(expected: str) -> re.Pattern:
    return re.compile("".join(".*" if part == "..." else re.escape(part)
                              for part in re.split(r"(\.\.\.)", expected)) + r"\Z")


_NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def _significant_digits(number: str) -> int:
    return len(re.sub(r"[eE].*$", "", number).replace("-", "").replace("+", "").replace(".", "").lstrip("0"))


def _line_matches(expected: str, actual: str) -> bool:
    """One line: exact (with ``...``), or equal but for full-precision numbers within a relative 1e-12."""
    if _line_pattern(expected).match(actual):
        return True
    if "..." in expected or _NUMBER.split(expected) != _NUMBER.split(actual):
        return False
    pairs = zip(_NUMBER.findall(expected), _NUMBER.findall(actual), strict=True)
    return all(e == a or (min(_significant_digits(e), _significant_digits(a)) >= 15
                          and abs(float(e) - float(a)) <= 1e-12 * abs(float(e))) for e, a in pairs)


def output_matches(expected: list[str], actual: list[str]) -> bool:
    """Whether the printed lines match the README's, with ``...`` as described in the module docstring."""
    expected, actual = _normalise(expected), _normalise(actual)

    def match(e: int, a: int) -> bool:
        if e == len(expected):
            return a == len(actual)
        if expected[e].strip() == "...":
            return any(match(e + 1, k) for k in range(a, len(actual) + 1))
        return a < len(actual) and _line_matches(expected[e], actual[a]) and match(e + 1, a + 1)

    return match(0, 0)


def _environment() -> dict:
    env = dict(os.environ, PATH=f"{VENV_BIN}{os.pathsep}{os.environ.get('PATH', '')}", PYTHONUNBUFFERED="1",
               MPLBACKEND="Agg")
    env.pop("PYTHONPATH", None)
    return env


def run_shell_block(block: Block, folder: Path) -> str | None:
    """Run the block's commands in ``folder``; the reason it was not run, when none of its commands runs."""
    commands = shell_commands(block)
    reasons = [skip_reason(command.text) for command in commands]
    if all(reasons):
        return "; ".join(sorted(set(reasons)))
    for command, reason in zip(commands, reasons):
        if reason:
            continue
        result = subprocess.run(["bash", "-c", command.text], cwd=folder, env=_environment(), text=True,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=TIMEOUT_S)
        printed = result.stdout.splitlines()
        where = f"README.md line {block.line}: `{command.text}`"
        if command.expected is None:
            assert result.returncode == 0, f"{where} exited {result.returncode}:\n{result.stdout}"
            continue
        error = any(re.match(r"doe [\w-]+: error:", line) for line in command.expected)
        assert result.returncode == (2 if error else 0), f"{where} exited {result.returncode}:\n{result.stdout}"
        assert output_matches(command.expected, printed), (
            f"{where} printed\n" + "\n".join(printed) + "\n--- the README shows ---\n" + "\n".join(command.expected))
    return None


_EXPECT = re.compile(r"^(?P<indent>\s*)(?P<expression>[^#].*?)\s+# -> (?P<text>.*)$")


def python_script(block: Block) -> str:
    """The block as a script; ``EXPRESSION  # -> TEXT`` lines become checks of ``str(EXPRESSION)``."""
    lines = []
    for number, line in enumerate(block.text.splitlines(), start=block.line + 1):
        match = _EXPECT.match(line)
        if match:
            line = (f"{match['indent']}__readme_expect__({match['expression']}, {match['text'].rstrip()!r}, "
                    f"{number})")
        lines.append(line)
    check = ("def __readme_expect__(value, text, line):\n"
             "    if str(value).rstrip() != text:\n"
             "        raise SystemExit(f'README.md line {line}: got {value!s} where the README shows {text}')\n")
    return check + "\n".join(lines) + "\n"


def run_python_block(block: Block, folder: Path) -> str | None:
    script = folder / f"readme_block_{block.line}.py"
    script.write_text(python_script(block))
    try:
        result = subprocess.run([str(VENV_BIN / "python"), script.name], cwd=folder, env=_environment(),
                                text=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=TIMEOUT_S)
    finally:
        script.unlink()
    assert result.returncode == 0, f"README.md line {block.line} (python) exited {result.returncode}:\n{result.stdout}"
    return None


@pytest.fixture(scope="session")
def section_folders(tmp_path_factory):
    """The folder each block of a section left behind: ``{(section, number): path}``, filled as blocks run."""
    return {"root": tmp_path_factory.mktemp("readme-states"), "states": {}, "skipped": {}}


def _state_before(block: Block, folders: dict) -> Path | None:
    """The folder this block starts from: the previous block's of its section (run now if it has not run)."""
    earlier = [b for b in RUN_BLOCKS if b.section == block.section and b.number < block.number]
    if earlier:
        return _state_after(earlier[-1], folders)
    source = SECTION_STARTS_FROM.get(block.section)
    if source:
        return _state_after([b for b in RUN_BLOCKS if b.section == source][-1], folders)
    return None


def _state_after(block: Block, folders: dict) -> Path:
    """The folder after this block ran (run now, after the blocks before it, unless it has run)."""
    key = (block.section, block.number)
    if key not in folders["states"]:
        start = _state_before(block, folders)
        folder = folders["root"] / block.id
        shutil.rmtree(folder, ignore_errors=True)  # what a failed attempt left
        if start is not None:
            shutil.copytree(start, folder, symlinks=True)
        else:
            folder.mkdir()
        for name, source in READER_FILES.get(block.section, {}).items():
            shutil.copyfile(ROOT / source, folder / name)
        skipped = _run_block(block, folder)
        folders["states"][key] = folder
        folders["skipped"][key] = skipped
    return folders["states"][key]


def _run_block(block: Block, folder: Path) -> str | None:
    if block.language in PYTHON_LANGUAGES:
        return run_python_block(block, folder)
    return run_shell_block(block, folder)


def section_group(section: str) -> str:
    """The xdist group of a section's blocks: the section its first block starts from (followed to the first),
    so that a chain of sections runs in order in one worker of ``pytest -n`` and never twice."""
    while section in SECTION_STARTS_FROM:
        section = SECTION_STARTS_FROM[section]
    return f"readme:{section}"


def _block_marks(block: Block) -> list:
    return [pytest.mark.xdist_group(section_group(block.section))] + (
        [pytest.mark.slow] if block.id in SLOW_BLOCKS else [])


@pytest.mark.parametrize("block", [pytest.param(block, id=block.id, marks=_block_marks(block)) for block in RUN_BLOCKS])
def test_readme_block(block, section_folders):
    """The block runs in a fresh folder (after the earlier blocks of its section) and prints what it shows."""
    _state_after(block, section_folders)
    skipped = section_folders["skipped"][(block.section, block.number)]
    if skipped:
        pytest.skip(skipped)


@pytest.mark.xdist_group(section_group("Writing a new study"))
def test_new_study_template_writes_its_report(section_folders):
    """The README's study template (run as a script by its block above) writes the files it promises."""
    block = next(b for b in RUN_BLOCKS if b.section == "Writing a new study")
    out = _state_after(block, section_folders) / "results" / "my_study"
    validation_page = {"validation.csv", "validation.html", "mass_fractions.csv", "mass_fractions.html",
                       "figure-validation-stht-am.png", "figure-validation-stht-am.svg"}
    assert {p.name for p in out.iterdir()} == {"metrics.csv", "metrics.html", "report.pdf", "index.html",
                                               "manifest.json"} | validation_page


def test_python_output_convention_checks_the_value(tmp_path):
    good = Block("s", 1, 10, "python", "x = [1, 2]\nlen(x)   # -> 2\n")
    assert run_python_block(good, tmp_path) is None
    bad = Block("s", 1, 10, "python", "x = [1, 2]\nlen(x)   # -> 3\n")
    with pytest.raises(AssertionError, match="README.md line 12: got 2 where the README shows 3"):
        run_python_block(bad, tmp_path)


def test_blocks_are_found_and_named_uniquely():
    ids = [block.id for block in RUN_BLOCKS]
    assert len(ids) == len(set(ids))
    assert any(block.section.startswith("For seat designers") for block in RUN_BLOCKS)
    assert len(RUN_BLOCKS) >= 25


def test_output_matching_rules():
    """The comparison is strict but for trailing spaces and the documented ``...``."""
    assert output_matches(["a  ", "b", ""], ["a", "b"])
    assert not output_matches(["a"], ["a", "b"])
    assert not output_matches(["a", "b"], ["a", "c"])
    assert output_matches(["head", "   ...", "tail"], ["head", "x", "y", "tail"])
    assert output_matches(["head", "...", "tail"], ["head", "tail"])
    assert output_matches(["note: values (...)"], ["note: values (compared with nothing)"])
    assert not output_matches(["note: values (...)"], ["note: other values (x)"])
    # full-precision floats: round-off in the last digits; anything printed shorter is compared exactly
    assert output_matches(["x,0.8899354444372142,1.0"], ["x,0.8899354444372222,1.0"])
    assert not output_matches(["x,0.8899354444372142"], ["x,0.8899354444382142"])
    assert not output_matches(["x,0.889935"], ["x,0.889936"])
    assert not output_matches(["x,0.8899354444372142,1.0"], ["y,0.8899354444372142,1.0"])


def test_commands_of_a_transcript_and_of_a_plain_block():
    transcript = Block("s", 1, 1, "sh", "$ doe a \\\n    --b 1\nprinted\n$ doe c\n")
    assert [(c.text, c.expected) for c in shell_commands(transcript)] == [
        ("doe a \\\n    --b 1", ["printed"]), ("doe c", [])]
    plain = Block("s", 2, 1, "sh", "# a comment\ndoe x   # note\n\ndoe y \\\n  --z\n")
    assert [(c.text, c.expected) for c in shell_commands(plain)] == [("doe x   # note", None),
                                                                     ("doe y \\\n  --z", None)]
    assert skip_reason("make test        # the full test suite")
    assert skip_reason("doe calibrate --target iso5982|FILE --param NAME[=LOW:HIGH]")
    assert skip_reason("doe reproduce --quick") is None
    assert skip_reason("doe population --n 100000 --band 4:6 --seed 1 --out results/population") is None


def test_import_doe_reaches_what_the_readme_calls_and_stays_light():
    """Every ``doe.x.y`` the README names resolves after a bare ``import doe`` (sub-packages and modules are
    imported on first use), and ``import doe`` alone loads neither statsmodels nor matplotlib."""
    names = sorted(set(re.findall(r"`(doe(?:\.[A-Za-z_]\w*)+)", README)))
    assert "doe.analysis.analyze" in names and "doe.experiment.run.run_design" in names
    code = ("import sys, functools, doe\n"
            "light = [m for m in ('statsmodels', 'matplotlib', 'doe.analysis') if m in sys.modules]\n"
            "missing = []\n"
            f"for name in {names!r}:\n"
            "    try:\n"
            "        functools.reduce(getattr, name.split('.')[1:], doe)\n"
            "    except AttributeError as exc:\n"
            "        missing.append(f'{name}: {exc}')\n"
            "print(light, missing, callable(doe.analysis.analyze))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split(None, 2)[:2] == ["[]", "[]"], out
    assert out.strip().endswith("True"), out


def test_a_name_that_is_not_a_module_is_an_attribute_error():
    import doe

    with pytest.raises(AttributeError, match="no attribute 'no_such_module'"):
        doe.no_such_module  # noqa: B018
    with pytest.raises(AttributeError, match="no attribute 'no_such_module'"):
        doe.experiment.no_such_module  # noqa: B018
    assert not hasattr(doe, "_private")


def test_readme_cites_only_files_in_the_clone():
    assert "shared/" not in README  # the steering folder is not part of a clone
    links = [target for target in re.findall(r"\]\(([^)#\s]+)", README) if "://" not in target]
    paths = re.findall(r"`((?:doe|studies|tests|benchmarks|docs)/[\w./-]+)`", README)
    assert "docs/ERRATA.md" in links
    for path in links + paths:
        assert (ROOT / path).exists(), path


def test_errata_cites_the_paper_and_every_fixed_choice():
    errata = " ".join((ROOT / "docs" / "ERRATA.md").read_text().split())
    assert "Evaluation of human seated posture exposure to low-frequency vibrations using biodynamic model" in errata
    for topic in ("Tables 8-13 follow exactly from Table 7", "Table 7 does not follow from Table 2", "## Units",
                  "## Equations", "3 x 3 grid", "9.867606", "C4 = 2 beta_3"):
        assert topic in errata, topic


def test_other_models_spec_example_is_the_shipped_model():
    from importlib import resources

    block = next(b for b in BLOCKS if b.section == "Other published models" and b.language == "json")
    shown = json.loads(block.text)
    shipped = json.loads(resources.files("doe.data").joinpath("models/two_path_example.json").read_text())
    assert shown["nodes"] == shipped["nodes"] and shown["elements"] == shipped["elements"]
    assert shown["head"] == shipped["head"] and shown["provenance"]["status"] == shipped["provenance"]["status"]
