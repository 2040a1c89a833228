"""A user's CSV, read so that nothing is read wrongly: what pandas would misread is refused by name.

pandas reads a semicolon-separated file as one column, renames a column
given twice to ``x.1``, pads a short row with NaN and stops on a long one
with a tokenizer message. :func:`read_csv_checked` refuses each with one
line naming the file (and the line), before any value is used; the subjects
table (``--subjects``, ``--from``), the design worksheet (``doe run``) and the
table of experiments (``doe analyze``) are all read through it. A path is
read with a bound (:func:`doe.inputs.read_input_bytes`, at most
:data:`doe.limits.INPUT_TABLE_BYTES`; a FIFO or a device is refused), and so
is a Parquet file (:func:`read_parquet_checked`).
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import pandas as pd

from .csvtext import restore_formulas
from .errors import DoeInputError
from .inputs import check_input_file, read_input_bytes
from .limits import INPUT_TABLE_BYTES


def read_csv_checked(source, name: str, what: str = "CSV", comment_lines: str | None = None,
                     **options) -> pd.DataFrame:
    """A user's CSV (a path, or its bytes) read with pandas, refusing what pandas would read wrongly.

    ``name`` is how messages call the file (its path, or "standard input"), ``what`` what it should
    be ("design table"). Refused, each with one line naming the file: an empty file; a file that is
    not UTF-8; a header separated by semicolons or tabs (pandas would see one column); a column name
    given twice (pandas would rename it ``x.1``); a row with fewer or more fields than the header
    (pandas would pad it with NaN, or stop with a parser error), by its line number. Lines starting
    with ``comment_lines`` (for example ``"#"``) are read as blank lines, so line numbers stay the file's.
    """
    data = source if isinstance(source, bytes) else read_input_bytes(Path(source), name, what, INPUT_TABLE_BYTES)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise DoeInputError(f"{name}: not a readable {what} (not UTF-8 text)") from None
    if comment_lines:
        text = "".join("\n" if line.lstrip().startswith(comment_lines) else line
                       for line in text.splitlines(keepends=True))
    first = next((line for line in io.StringIO(text) if line.strip()), None)
    if first is None:
        raise DoeInputError(f"{name}: not a readable {what} (the file is empty)")
    first = first.rstrip("\r\n")
    header = next(csv.reader([first]))
    for separator, called in ((";", "semicolon"), ("\t", "tab")):
        if len(header) == 1 and separator in first:
            raise DoeInputError(f"{name}: the header looks {called}-separated ({first[:60]!r}); doe reads "
                                "comma-separated CSV: save the file with commas as separators")
    stripped = [column.strip() for column in header]
    repeated = sorted({column for column in stripped if stripped.count(column) > 1})
    if repeated:
        raise DoeInputError(f"{name}: column {repeated[0]!r} appears more than once in the header")
    try:
        frame = pd.read_csv(io.StringIO(text), **options)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, ValueError) as exc:
        _refuse_ragged(text, len(header), name, what)
        reason = str(exc).strip().splitlines()[-1] if str(exc).strip() else type(exc).__name__
        raise DoeInputError(f"{name}: not a readable {what} (malformed CSV: {reason})") from None
    if frame.isna().to_numpy().any():  # pandas pads a short row with NaN: tell it from an empty cell
        _refuse_ragged(text, len(header), name, what)
    return restore_formulas(frame)  # a text cell doe wrote as '=... (against CSV injection) reads back as =...


def read_parquet_checked(path, name: str, what: str = "table") -> pd.DataFrame:
    """A user's Parquet file: a regular file within :data:`doe.limits.INPUT_TABLE_BYTES`, and whose decoded
    size (rows x columns x 8 bytes, from its metadata) fits in memory; one line if not, or if unreadable."""
    from .limits import check_memory

    check_input_file(path, name, what, INPUT_TABLE_BYTES)
    try:
        import pyarrow.parquet as pq

        meta = pq.ParquetFile(path).metadata
        check_memory(8.0 * meta.num_rows * max(1, meta.num_columns) * 2, f"reading {name}")
        return pd.read_parquet(path)
    except DoeInputError:
        raise
    except (ImportError, OSError, ValueError) as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise DoeInputError(f"{name}: not a readable {what} ({reason})") from None


def _refuse_ragged(text: str, width: int, name: str, what: str) -> None:
    found = _ragged_line(text, width)
    if found is not None:
        line, fields = found
        kind = "a short row" if fields < width else "a row with extra fields"
        raise DoeInputError(f"{name}: not a readable {what} (malformed CSV: line {line} has {fields} fields where "
                            f"the header has {width}: {kind})")


def _ragged_line(text: str, width: int) -> tuple[int, int] | None:
    """(line number, field count) of the first non-blank record whose field count is not ``width``."""
    reader = csv.reader(io.StringIO(text))
    for record in reader:
        if record and len(record) != width and any(field.strip() for field in record):
            return reader.line_num, len(record)
    return None
