"""Fast CSV text of a design worksheet: the bytes pandas writes, assembled with numpy in bulk.

A design worksheet of a million runs has tens of millions of fields, but a
factorial or response-surface column holds a handful of distinct values (-1,
0, +1 and their natural values), and its run numbers are integers. So each
column becomes one *field* of whole little-endian 32-bit words, NUL-padded;
the rows are assembled in a word matrix (one column of words at a time, no
byte-by-byte copies) whose NUL bytes are dropped at the end. The first byte
of each field is left NUL for its separator, and each row begins with its
newline (the header is written without one, the last row gets one after it):

* a column of few distinct values: codes into a table of their texts, each
  text formatted once (``repr``, as pandas writes a float64 by default, or
  ``float_format``); runs of such
  columns are merged into one table of their joint texts (at most
  :data:`MAX_JOINT_TEXTS` entries), so a 2^20 factorial's 40 factor columns
  take four lookups per row, not forty;
* a column of many distinct non-negative integers (``StdOrder``,
  ``RunOrder``): decimal digits four at a time from a table of ``0000`` ..
  ``9999``;
* a float column given a number of ``decimals`` whose values all hold
  exactly that many decimals (a Latin hypercube's, rounded by its generator):
  fixed-point text with at most that many decimals, trailing zeros dropped
  (one kept: ``0.5``, ``2.0``), with the same digit tables. With at most 15
  significant digits and no value below 1e-4 that text is the value's
  ``repr`` (the shortest text that reads back to it: two decimals of at most
  15 digits never share a float64); a column that fails these checks is
  formatted value by value.

Anything pandas formats in ways of its own (booleans, floats among labels)
is left to pandas.
"""

from __future__ import annotations

import functools
import re

import numpy as np
import pandas as pd

#: Float format for every CSV the package writes: None, pandas' default, each float64 as its shortest round-trip
#: text (Python's ``repr``: ``49.62``, ``1.0``, ``5e-05``), which reads back to the identical float, so reruns
#: are bit-identical and no cell shows float noise (``49.619999999999997`` was ``%.17g``'s).
CSV_FLOAT_FORMAT = None
#: Rows assembled at a time (bounds the memory of the word matrix).
CSV_TEXT_CHUNK_ROWS = 8192
#: Largest table of joint texts made by merging neighbouring columns of few distinct values.
MAX_JOINT_TEXTS = 4096
#: A column with at most this many distinct values among its first rows is coded by comparisons.
_FEW_VALUES = 8


#: First characters that make a spreadsheet read a text cell as a formula (OWASP, "CSV Injection").
FORMULA_STARTS = ("=", "+", "-", "@", "\t", "\r")
#: A decimal number written as text (``-1``, ``+2.5e3``): a spreadsheet reads it as a number, not a formula.
_NUMBER_TEXT = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")


def _formula_like(value) -> bool:
    return isinstance(value, str) and value[:1] in FORMULA_STARTS and not _NUMBER_TEXT.fullmatch(value)


def _escaped(value) -> bool:
    """A text the guard wrote: one or more ``'`` before a formula-like text (no recursion: a cell of many
    ``'`` cannot exhaust the stack)."""
    return isinstance(value, str) and value[:1] == "'" and _formula_like(value.lstrip("'"))


def restore_formulas(frame: pd.DataFrame) -> pd.DataFrame:
    """The inverse of :func:`neutralize_formulas`: each text cell ``'`` + formula-like text loses its ``'``,
    so that a table doe wrote reads back to the values it held (``=1+2``, not ``'=1+2``). A text that began
    with ``'`` before a formula-like text was written with one more ``'``, so it reads back whole too. A frame
    without such a cell is returned itself (no copy)."""
    out = frame
    for position in range(frame.shape[1]):
        column = frame.iloc[:, position]
        if not (column.dtype == object or isinstance(column.dtype, pd.StringDtype)):
            continue
        escaped = {value for value in pd.unique(column.to_numpy(dtype=object)) if _escaped(value)}
        if escaped:
            out = frame.copy() if out is frame else out
            out.isetitem(position, column.where(~column.isin(escaped), column.str[1:]))
    return out


def neutralize_formulas(frame: pd.DataFrame) -> pd.DataFrame:
    """``frame`` with each text cell that begins with ``=``, ``+``, ``-``, ``@``, a tab or a carriage return
    prefixed by ``'`` (OWASP's rule against CSV injection), so that a spreadsheet shows it as text; so is a
    text that is already ``'`` before such a text, so that :func:`restore_formulas` reads every value back.

    Only text: numbers (a negative number, a number written as text such as ``-1``) are left as they
    are, and a frame without such a cell is returned itself (no copy). Parquet files keep the text intact.
    """
    out = frame
    for position, name in enumerate(frame.columns):
        column = frame.iloc[:, position]
        if not (column.dtype == object or isinstance(column.dtype, (pd.CategoricalDtype, pd.StringDtype))):
            continue
        risky = {value for value in pd.unique(column.to_numpy(dtype=object)) if _formula_like(value) or _escaped(value)}
        if risky:
            out = frame.copy() if out is frame else out
            values = column.astype(object)
            out.isetitem(position, values.where(~values.isin(risky), "'" + values.astype(str)))
    return out


def _words(texts) -> np.ndarray:
    """Texts of at most four bytes as little-endian words (shorter ones NUL-padded at the end)."""
    return np.frombuffer(np.array(list(texts), dtype="S4").tobytes(), dtype="<u4")


@functools.lru_cache(maxsize=None)
def _head_table(width: int, separator: bytes, blank_zero: bool, point: bool = False) -> np.ndarray:
    """First words of numbers: the separator, a sign slot (``width`` 1 or 2), then ``width`` digits NUL-padded
    and, with ``point`` (``width`` 1), the decimal point.

    Entry ``d`` is the top digits ``d``, entry ``10^width + d`` the same with "-" in the sign slot;
    ``blank_zero``: 0 writes no digit (more digits follow)."""
    texts = []
    for negative in (False, True):
        sign = (b"-" if negative else b"\0") if width < 3 else b""
        for d in range(10 ** width):
            digits = b"\0" * width if blank_zero and d == 0 else (b"%*d" % (width, d)).replace(b" ", b"\0")
            texts.append(separator + sign + digits + (b"." if point else b""))
    return _words(texts)


@functools.lru_cache(maxsize=None)
def _group_table(last: bool) -> np.ndarray:
    """Words of four digits: entry ``g`` zero-padded ("0042"); entry ``10^4 + g`` while only zeros came
    before, NUL-padded, and all NUL for 0 unless it is the ``last`` group ("0")."""
    zero = [b"%04d" % g for g in range(10_000)]
    leading = [(b"%4d" % g).replace(b" ", b"\0") if g or last else b"\0" * 4 for g in range(10_000)]
    return _words(zero + leading)


@functools.lru_cache(maxsize=None)
def _fraction_tables(words: int, digits: int, point: bool) -> tuple:
    """Words of ``digits`` decimals, four each, the first led by "." and three digits if ``point``;
    digits past ``digits`` (in the last word) NUL."""
    four = _words(b"%04d" % g for g in range(10_000))
    tables = ([_words(b".%03d" % d for d in range(1000))] if point else [four]) + [four] * (words - 1)
    extra = 4 * words - point - digits
    if extra:
        tables[-1] = tables[-1] & np.uint32((1 << (8 * (4 - extra))) - 1)
    return tuple(tables)


def _csv_field(text: str) -> str:
    """A field as the csv module writes it with minimal quoting (pandas' default)."""
    if any(ch in text for ch in ',"\r\n'):
        return '"' + text.replace('"', '""') + '"'
    return text


def _integer_words(out: np.ndarray, values: np.ndarray, head: int, separator: bytes, negative=None) -> None:
    """Non-negative integers into the words of ``out`` (rows, 1 + groups): the first word holds the
    separator, the sign (``head`` 2; where ``negative``) and the top ``head`` digits, each further word four
    digits; leading zeros NUL, 0 written "0". Digits are split off from the right."""
    groups = out.shape[1] - 1
    for k in range(groups, 0, -1):
        higher = values // 10_000
        # Entries 10^4 on: only zeros above this group (NUL-padded, all NUL for 0 but in the last group).
        out[:, k] = _group_table(k == groups)[values - higher * 10_000 + (higher == 0) * 10_000]
        values = higher
    out[:, 0] = _head_table(head, separator, groups > 0)[values if negative is None
                                                          else values + negative * 10 ** head]


def _groups_after(head: int, largest) -> int:
    """Words of four digits needed after a first word of ``head`` digits to write integers up to ``largest``."""
    return max(0, -(-(len(str(int(largest))) - head) // 4))


class _Table:
    """A column (or a run of columns) as codes into a table of texts."""

    def __init__(self, codes: np.ndarray, texts: list[bytes]):
        self.codes, self.texts = codes, texts
        self.words = -(-(1 + max(map(len, texts))) // 4)  # byte 0 of the first word: the separator
        self._separator = self._table = None  # the texts as words, made for the separator of the first fill

    def fill(self, out: np.ndarray, first: int, last: int, separator: bytes) -> None:
        if self._separator != separator:
            padded = np.array([separator + t for t in self.texts], dtype=f"S{4 * self.words}")
            self._table = np.frombuffer(padded.tobytes(), dtype="<u4").reshape(-1, self.words).T.copy()
            self._separator = separator
        codes = self.codes[first:last]
        for k in range(self.words):
            out[:, k] = self._table[k][codes]

    def joined(self, other: "_Table") -> "_Table":
        """This field and the next as one (texts "a,b"; codes a * len(other) + b)."""
        codes = self.codes.astype(np.uint32) * np.uint32(len(other.texts)) + other.codes
        texts = [a + b"," + b for a in self.texts for b in other.texts]
        return _Table(codes.astype(np.uint16 if len(texts) <= 65_536 else np.uint32), texts)


class _Digits:
    """Non-negative integers (< 10^18) as decimal digits."""

    def __init__(self, values: np.ndarray):
        self.values = values
        self.words = 1 + _groups_after(3, values.max())

    def fill(self, out: np.ndarray, first: int, last: int, separator: bytes) -> None:
        _integer_words(out, self.values[first:last].astype(np.int64, copy=False), 3, separator)


class _Fixed:
    """Floats that hold exactly ``decimals`` decimals, as ``[-]int.frac`` with ``decimals`` digits after the point.

    Words: [separator, sign, two integer digits], further integer digits, then "." and the fraction's digits;
    below 10, [separator, sign, the integer digit, "."] and the fraction's digits.
    """

    def __init__(self, values: np.ndarray, decimals: int, trim: bool = True):
        self.values, self.decimals, self.trim = values, decimals, trim
        self.scale = 10.0 ** decimals
        largest = np.abs(values).max()
        self.point_in_head = bool(decimals and largest < 10)
        self.int_words = 1 + _groups_after(2, largest)
        self.frac_words = -(-(decimals + (not self.point_in_head)) // 4) if decimals else 0
        self.words = self.int_words + self.frac_words

    def fill(self, out: np.ndarray, first: int, last: int, separator: bytes) -> None:
        values = self.values[first:last]
        digits = np.rint(np.abs(values) * self.scale).astype(np.int64)
        if self.decimals:
            # The fraction zero-padded to whole words, split off from the right four digits at a time (the
            # first word three after the point unless the point is in the head); what is left is the integer part.
            point = not self.point_in_head
            keep = self._kept_decimals(digits) if self.trim else None
            digits = digits * 10 ** (4 * self.frac_words - point - self.decimals)
            tables = _fraction_tables(self.frac_words, self.decimals, point)
            for k in range(self.frac_words - 1, -1, -1):
                group = 1000 if k == 0 and point else 10_000
                higher = digits // group
                out[:, self.int_words + k] = tables[k][digits - higher * group]
                if keep is not None:
                    # Trailing zeros become NUL (dropped): the bytes kept in this word are the point (word 0 of
                    # a point not in the head) and the decimals up to the last significant one.
                    start = 4 * k - point
                    lanes = np.clip(keep - start, 0, 4) if not (k == 0 and point) else 1 + np.clip(keep, 0, 3)
                    out[:, self.int_words + k] &= _LANE_MASKS[lanes]
                digits = higher
        if self.point_in_head:
            out[:, 0] = _head_table(1, separator, False, True)[digits + np.signbit(values) * 10]
        else:
            _integer_words(out[:, :self.int_words], digits, 2, separator, np.signbit(values))


    def _kept_decimals(self, scaled: np.ndarray) -> np.ndarray:
        """Decimals up to the last non-zero one (at least one, as ``repr`` writes ``2.0``) of each value,
        from its scaled integer ``|value| * 10^decimals``: one fewer for each power of ten dividing it."""
        keep = np.full(len(scaled), self.decimals, dtype=np.int64)
        for k in range(1, self.decimals):
            keep -= (scaled % 10 ** k == 0)
        return keep


#: Word masks keeping the first n bytes (little-endian lanes), n = 0..4.
_LANE_MASKS = np.array([(1 << (8 * n)) - 1 for n in range(5)], dtype="<u4")


def _codes(values: np.ndarray):
    """(codes, distinct values) of a column: by comparisons when its first rows hold a few values, else hashing."""
    if values.dtype.kind in "iuf" and len(values):
        head = pd.unique(values[:4096])
        if len(head) <= _FEW_VALUES:
            codes = np.zeros(len(values), dtype=np.uint8)
            matched = np.zeros(len(values), dtype=bool)
            for i, value in enumerate(head):
                equal = values == value
                codes += equal.view(np.uint8) * np.uint8(i)
                matched |= equal
            if matched.all():
                return codes, head
    return pd.factorize(values, use_na_sentinel=True)


def _table_field(values: np.ndarray, float_format: str | None):
    """A column as codes into its distinct values' texts, or None where pandas' own writer is needed."""
    kind = values.dtype.kind
    if kind == "f" and (np.signbit(values) & (values == 0)).any():
        return None  # -0.0 equals 0.0 as a key, but pandas writes it "-0.0"
    codes, uniques = _codes(values)
    if kind == "f" and float_format is None:
        if values.dtype != np.float64:
            return None  # pandas writes a float32 by its own shortest text
        joined = "".join(repr(u) + "\x1f" for u in np.asarray(uniques).tolist())
    elif kind in "iuf":
        uniques = np.asarray(uniques).tolist()
        # One %-format over all distinct values runs the formatting loop in C.
        joined = (("%d" if kind in "iu" else float_format) + "\x1f") * len(uniques) % tuple(uniques)
    elif kind == "O":
        if any(isinstance(u, (float, bool, np.floating, np.bool_)) or u == "" for u in uniques):
            return None
        joined = "".join(_csv_field(str(u)) + "\x1f" for u in uniques)
    else:
        return None
    texts = joined.encode("utf-8").split(b"\x1f")  # the last piece is empty: the field of a missing value
    codes = np.where(codes < 0, len(texts) - 1, codes)
    small = np.uint8 if len(texts) <= 256 else np.uint16 if len(texts) <= 65_536 else np.uint32
    return _Table(codes.astype(small), texts)


def _fixed_field(values: np.ndarray, decimals, float_format: str | None = CSV_FLOAT_FORMAT):
    """A float column as fixed-point text of ``decimals`` decimals if every value holds exactly that many;
    with the default ``float_format`` (``repr``), trailing zeros dropped, and only where that text is the
    ``repr`` of every value (at most 15 significant digits, no value below 1e-4 but 0)."""
    if values.dtype != np.float64 or not len(values) or not isinstance(decimals, (int, np.integer)) \
            or not 0 <= decimals <= 15:
        return None
    trim = float_format is None
    decimals = max(int(decimals), 1) if trim else int(decimals)  # repr writes a whole number 58.0
    scale = 10.0 ** decimals
    largest = 1e15 if trim else 2.0 ** 52
    with np.errstate(invalid="ignore", over="ignore"):
        for first in range(0, len(values), CSV_TEXT_CHUNK_ROWS):  # in pieces that stay in cache
            magnitude = np.abs(values[first:first + CSV_TEXT_CHUNK_ROWS])
            scaled = np.rint(magnitude * scale)
            if not (scaled.max() < largest and (scaled / scale == magnitude).all()):
                return None
            if trim and not ((magnitude == 0) | (magnitude >= 1e-4)).all():
                return None
    return _Fixed(values, decimals, trim)


def _field(values: np.ndarray, float_format: str | None, decimals=None):
    if decimals is not None:
        fixed = _fixed_field(values, decimals, float_format)
        if fixed is not None:
            return fixed
    if values.dtype.kind in "iu" and len(values) and 0 <= values.min() and values.max() < 10 ** 18 \
            and len(np.unique(values[:1000])) > 100:
        return _Digits(values)  # many distinct non-negative integers (StdOrder, RunOrder)
    return _table_field(values, float_format)


def _merged(fields: list) -> list:
    """Neighbouring table fields joined while their joint table stays within :data:`MAX_JOINT_TEXTS` texts."""
    out = []
    for field in fields:
        previous = out[-1] if out else None
        if isinstance(field, _Table) and isinstance(previous, _Table) \
                and len(previous.texts) * len(field.texts) <= MAX_JOINT_TEXTS:
            out[-1] = previous.joined(field)
        else:
            out.append(field)
    return out


def csv_chunks(frame: pd.DataFrame, float_format: str | None = CSV_FLOAT_FORMAT, decimals: dict | None = None):
    """The CSV of ``frame`` (no index, ``\\n`` line ends) as successive pieces of bytes (the header, then
    :data:`CSV_TEXT_CHUNK_ROWS` rows at a time, then the last newline).

    Their bytes are those of ``frame.to_csv(index=False, float_format=float_format, lineterminator="\\n")``,
    (with the default ``float_format`` None, each float64 as its ``repr``). The columns named in
    ``decimals`` (column -> number of decimals, 0-15) whose values all hold exactly that many decimals are
    written as fixed-point text with trailing zeros dropped (``58.12345678901``, ``0.5``): the same ``repr``
    text, assembled from digit tables (module docstring).
    """
    decimals = decimals or {}
    frame = neutralize_formulas(frame)
    fields = []
    for name in frame.columns:
        field = _field(frame[name].to_numpy(), float_format, decimals.get(name))
        if field is None:
            yield frame.to_csv(index=False, float_format=float_format, lineterminator="\n").encode("utf-8")
            return
        fields.append(field)
    yield ",".join(_csv_field(str(name)) for name in frame.columns).encode("utf-8")
    fields = _merged(fields)
    starts = np.concatenate([[0], np.cumsum([field.words for field in fields])]).tolist()
    n_rows = len(frame)
    # One word matrix, reused for every chunk: each field fills its words, its separator (a row's first: the
    # newline ending the row before) in the first byte.
    buffer = np.empty((min(CSV_TEXT_CHUNK_ROWS, n_rows), starts[-1]), dtype="<u4")
    for first in range(0, n_rows, CSV_TEXT_CHUNK_ROWS):
        last = min(first + CSV_TEXT_CHUNK_ROWS, n_rows)
        rows = buffer[:last - first]
        for j, field in enumerate(fields):
            field.fill(rows[:, starts[j]:starts[j + 1]], first, last, b"\n" if j == 0 else b",")
        yield rows.tobytes().translate(None, b"\0")  # the padding dropped
    yield b"\n"


def csv_bytes(frame: pd.DataFrame, float_format: str | None = CSV_FLOAT_FORMAT,
              decimals: dict | None = None) -> bytes:
    """:func:`csv_chunks` joined."""
    return b"".join(csv_chunks(frame, float_format, decimals))


def csv_text(frame: pd.DataFrame, float_format: str | None = CSV_FLOAT_FORMAT,
             decimals: dict | None = None) -> str:
    """:func:`csv_chunks` as one string: ``frame.to_csv(index=False, float_format=float_format,
    lineterminator="\\n")``, the same bytes, faster (but see ``decimals`` there)."""
    return csv_bytes(frame, float_format, decimals).decode("utf-8")
