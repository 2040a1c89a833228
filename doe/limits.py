"""Plausible bounds on every input, in one place, and the up-front cost of a request.

Every value a user gives -- a column of a subjects CSV, a model factor, a
command-line option -- is checked once, where it enters (the validator of its
table, :class:`doe.experiment.factors.ModelFactor`, the command's option
checks), against the :class:`Bound` listed here. A value outside its bound is
refused with one line naming the value, where it came from, the bound and why
the bound is there; nothing is computed from it. The README's "Inputs, limits
and outputs" table is :func:`bounds_table`.

The bounds are not population percentiles. Each lies well beyond what a
seated adult (or the paper's model of one) can be, so a real person is never
refused; what they catch is garbage (``1e300``), a unit slip (millimetres or
metres where centimetres are meant, grams for kilograms) and requests whose
numbers would leave the floating-point range or the machine's memory.

Huge requests. :func:`check_memory` compares an estimate of the memory a
request needs with the memory available now (``MemAvailable`` of
``/proc/meminfo`` on Linux) and refuses one that cannot fit, saying how much
it would need; :func:`format_bytes` and :func:`format_duration` print the
estimates.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass

import numpy as np

from .errors import DoeInputError


@dataclass(frozen=True)
class Bound:
    """A closed interval ``[low, high]`` in ``unit``, and why a value outside it is refused."""

    low: float
    high: float
    unit: str
    reason: str
    integer: bool = False

    @property
    def text(self) -> str:
        unit = f" {self.unit}" if self.unit and self.unit != "1" else ""
        return f"{_number(self.low)} to {_number(self.high)}{unit}"

    def contains(self, values) -> np.ndarray:
        """Element-wise: finite, within ``[low, high]`` (and whole, for an integer bound)."""
        x = np.asarray(values, dtype=float)
        ok = np.isfinite(x) & (x >= self.low) & (x <= self.high)
        return ok & (x == np.round(x)) if self.integer else ok

    def check(self, value, where: str):
        """``value`` as a float (an int for an integer bound), or :class:`DoeInputError` naming ``where``."""
        try:
            number = float(value)
        except (TypeError, ValueError, OverflowError):
            raise DoeInputError(f"{where} {_shown(value)} is not a number") from None
        if not self.contains(number):
            raise DoeInputError(out_of_bounds(where, value, self))
        return int(number) if self.integer else number


def out_of_bounds(where: str, value, bound: Bound) -> str:
    """The one-line message for ``value`` (given at ``where``) outside ``bound``."""
    kind = "a whole number from" if bound.integer else "within"
    named = f"{where} {_shown(value)}" if where.startswith("-") else f"{where} = {_shown(value)}"
    if isinstance(value, (int, float, np.integer, np.floating)) and not math.isfinite(float(value)):
        return f"{named} is not a finite number (expected {kind} {bound.text}: {bound.reason})"
    return f"{named} is outside {bound.text} ({bound.reason})"


def _number(x: float) -> str:
    """``7500``, ``100 000``, ``4 294 967 295``, ``1e-06``, ``2.26e+10``: whole numbers in full, grouped."""
    if float(x).is_integer() and abs(x) < 1e10:
        return f"{int(x):,}".replace(",", " ") if abs(x) >= 1e4 else str(int(x))
    return f"{x:g}"


def _shown(value) -> str:
    """A value as the user typed it: ``1e+300``, ``nan``, ``'abc'`` (never ``np.float64(...)``)."""
    if isinstance(value, (np.generic,)):
        value = value.item()
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, int):
        return str(value)
    return repr(value)


# ----------------------------------------------------------------------------- anthropometry (Table 2 columns)

_UNIT_SLIP = "catches garbage and unit slips (mm or m for cm), not unusual people"
_STATURE = Bound(30.0, 300.0, "cm", "a standing or seated height of a person; " + _UNIT_SLIP)
_HEAD = Bound(5.0, 50.0, "cm", "a head dimension; " + _UNIT_SLIP)
_GIRTH = Bound(10.0, 200.0, "cm", "a circumference of neck or thigh; " + _UNIT_SLIP)
_TRUNK = Bound(5.0, 150.0, "cm", "a breadth, depth or height of the trunk; " + _UNIT_SLIP)
_LIMB = Bound(10.0, 120.0, "cm", "a limb length; " + _UNIT_SLIP)

#: Bounds of the columns of a subjects table (doe.model.anthropometry.SUBJECT_COLUMNS).
ANTHROPOMETRY_BOUNDS = {
    "mass_kg": Bound(10.0, 400.0, "kg", "the body mass of a person; catches garbage and grams for kilograms"),
    "age_years": Bound(0.0, 120.0, "years", "the age of a person"),
    "bmi_kg_m2": Bound(5.0, 150.0, "kg/m^2", "a body-mass index"),
    **{f"L{i}_cm": _STATURE for i in (1, 2, 3, 4, 5)},
    **{f"L{i}_cm": _HEAD for i in (6, 7, 8)},
    "L9_cm": _GIRTH, "L27_cm": _GIRTH,
    **{f"L{i}_cm": _TRUNK for i in (10, 11, 12, 24, 25, 26)},
    "L28_cm": _LIMB, "L29_cm": _LIMB,
}

# ----------------------------------------------------------------------------- model factors

_SCALE = Bound(0.1, 10.0, "1", "a factor of ten either way of the reference body; the paper studies 0.5-1.5")

#: Bounds of the numeric factors of doe.experiment.factors.MODEL_FACTORS (natural units), and of
#: the --k4-scale / --damping-scale options of doe frf and doe metrics.
FACTOR_BOUNDS = {
    "body_mass": ANTHROPOMETRY_BOUNDS["mass_kg"],
    "elastic_modulus_Pa": Bound(7.5e3, 22.6e9, "Pa", "E of eq. (8) between the tissue (7.5 kN/m^2) and bone "
                                                     "(22.6 GN/m^2) moduli of eq. (9)"),
    **{f"xi{i}": Bound(1e-3, 5.0, "1", "a Table 5 damping ratio (0.009-0.675 in the paper)") for i in (1, 2, 3, 4)},
    **{f"{symbol}{i}_scale": _SCALE for symbol in "mkc" for i in (1, 2, 3, 4)},
    "damping_scale": _SCALE,
}

_SEAT_SPRING = Bound(100.0, 1e8, "N/m", "a seat cushion or suspension spring (foam cushions are about 10^4-10^5 N/m)")
_SEAT_DAMPER = Bound(0.0, 1e6, "N s/m", "a seat cushion or suspension damper")
_SEAT_MASS = Bound(0.0, 500.0, "kg", "a seat or seat-frame mass")
FACTOR_BOUNDS.update({"seat_k_N_m": _SEAT_SPRING, "suspension_k_N_m": _SEAT_SPRING, "seat_c_N_s_m": _SEAT_DAMPER,
                      "suspension_c_N_s_m": _SEAT_DAMPER, "seat_mass_kg": _SEAT_MASS, "suspension_mass_kg": _SEAT_MASS})


def factor_bound(name: str, allow_zero: bool = False) -> Bound:
    """The bound of a numeric model factor: :data:`FACTOR_BOUNDS`; an element scale of any model
    (``k7_scale``) as the paper's; any other factor finite and positive (not negative with ``allow_zero``)."""
    if name in FACTOR_BOUNDS:
        return FACTOR_BOUNDS[name]
    if re.fullmatch(r"[mkc][1-9][0-9]*_scale", name):
        return _SCALE
    return Bound(0.0 if allow_zero else float(np.nextafter(0.0, 1.0)), math.inf, "",
                 "a finite number, not negative" if allow_zero else "a finite positive number")


# ----------------------------------------------------------------------------- the solver's chain (SI)

#: Element bounds of a chain of eq. (1) (doe.response.frf.check_chain): far beyond any body, seat or
#: vehicle model, and small enough that the continued fraction's |d|^2 ~ k^2 stays inside float range.
CHAIN_BOUNDS = {
    "mass_kg": Bound(1e-6, 1e6, "kg", "a lumped mass of a body or seat model"),
    "stiffness_N_m": Bound(1e-6, 1e12, "N/m", "a spring of a body or seat model; beyond 1e12 N/m the solver "
                                              "would leave the floating-point range"),
    "damping_N_s_m": Bound(0.0, 1e12, "N s/m", "a damper of a body or seat model"),
}



def check_chain_elements(mass_kg, stiffness_N_m, damping_N_s_m, labels=None, segment_names=None):
    """Masses and springs positive, dampers not negative, each within :data:`CHAIN_BOUNDS`.

    Arrays (n, N) of equal shape, taken as floats. The message names the body and the segment when
    ``labels`` (one per body) and ``segment_names`` (one per mass, head first) are given, else the
    array index.
    """
    arrays = {"mass_kg": mass_kg, "stiffness_N_m": stiffness_N_m, "damping_N_s_m": damping_N_s_m}
    for name, arr in arrays.items():
        bound = CHAIN_BOUNDS[name]
        ok = bound.contains(arr) & ((arr > 0) if bound.low > 0 or name != "damping_N_s_m" else True)
        if not np.all(ok):
            i, j = np.argwhere(~np.asarray(ok))[0]
            if labels is not None and segment_names is not None:
                where = f"body {labels[i]}, segment {segment_names[j]}: {name}"
            else:
                where = f"{name}[{i}, {j}]"
            raise DoeInputError(out_of_bounds(where, float(arr[i, j]), bound))


# ----------------------------------------------------------------------------- options

#: Frequencies (Hz) of a band, a grid or a --band: whole-body vibration is 0.1-80 Hz (ISO 2631-1 filters
#: reach 400 Hz); 1000 Hz leaves room for seat and vehicle work.
FREQUENCY_HZ = Bound(0.01, 1000.0, "Hz", "whole-body vibration lies far inside 0.01-1000 Hz")
#: Frequencies of doe frf (a linear grid may start at 0 Hz, the static limit).
FRF_POINTS = Bound(2, 1_000_000, "points", "a frequency response needs no more points than a screen or a "
                                           "page shows many times over", integer=True)
#: Coarse-grid points of the peak search (the lower bound depends on the band:
#: doe.response.metrics.minimum_grid_points).
GRID_POINTS_MAX = 100_000
POPULATION_N = Bound(1, 100_000_000, "persons", "10^8 persons estimate any share to +-0.01 %; more only costs "
                                                "hours and disk", integer=True)
MODEL_RUNS = Bound(1, 10_000_000, "model runs", "10^7 model runs already need about 6 GB of memory",
                   integer=True)
CHUNK_SIZE = Bound(1, 1_000_000, "rows", "rows per chunk; the work is split in chunks to bound memory",
                   integer=True)
WORKERS = Bound(1, 256, "processes", "local worker processes", integer=True)
SEED = Bound(0, 2 ** 32 - 1, "", "a seed is a 32-bit unsigned integer, what every generator behind doe takes",
             integer=True)
RESAMPLES = Bound(2, 100_000, "resamples", "bootstrap resamples of the confidence intervals", integer=True)
MORRIS_LEVELS = Bound(2, 100, "levels", "grid levels of the Morris design (even)", integer=True)
#: A significance level (``--alpha``, ``--reduce``, ``--alpha-enter``, ``--alpha-remove``; ``alpha=`` in Python).
SIGNIFICANCE = Bound(1e-10, 0.999, "1", "a significance level; below 1e-10 a confidence limit leaves the "
                     "floating-point range (1 - alpha/2 rounds to 1)")


# ----------------------------------------------------------------------------- input files (doe.inputs)

#: Largest input table (a design worksheet, a table of runs, a subjects CSV, a Parquet file) read, in bytes:
#: a worksheet of 10^7 runs of 40 factors is about 2.5 GB of CSV, far beyond any design doe makes (10^6 runs);
#: reading a table costs a few times its size in memory, estimated before it is read (check_memory).
INPUT_TABLE_BYTES = 4 * 1024 ** 3
#: Largest JSON, YAML or small CSV input (a preset, a model spec, a design specification, a moments or
#: target file, a vibration record header), in bytes: the shipped ones are under 100 kB.
INPUT_DOCUMENT_BYTES = 64 * 1024 ** 2
#: Deepest nesting of a JSON input (objects and arrays): doe's own JSON nests at most 5 deep.
JSON_MAX_DEPTH = 32
#: Memory a read costs, as a multiple of the bytes read (the text, pandas' parser and its frame).
READ_MEMORY_FACTOR = 6
#: Masses (nodes) of a general lumped model spec: a published whole-body model has at most a few dozen;
#: the general solver's work grows as the cube of the count (dense complex matrices per frequency).
MODEL_NODES = Bound(1, 500, "masses", "a lumped body or seat model of a few dozen masses; the general solver "
                                      "factorizes dense matrices whose cost grows as the cube of the count",
                    integer=True)


def check_option(value, bound: Bound, option: str):
    """An option's value checked against ``bound`` (None passes: the option was not given)."""
    return None if value is None else bound.check(value, option)


def bounds_table():
    """Every bound as a table (input, bound, unit, why): the README's table."""
    import pandas as pd

    rows = []
    groups = (("subjects CSV column", ANTHROPOMETRY_BOUNDS), ("model factor", FACTOR_BOUNDS),
              ("chain element (Python API)", CHAIN_BOUNDS))
    for kind, bounds in groups:
        for name, bound in bounds.items():
            rows.append((kind, name, f"{_number(bound.low)} to {_number(bound.high)}", bound.unit, bound.reason))
    for name, bound in (("--fmin, --fmax, --band", FREQUENCY_HZ), ("doe frf --points", FRF_POINTS),
                        ("doe population --n", POPULATION_N), ("doe sensitivity model runs", MODEL_RUNS),
                        ("--chunk-size", CHUNK_SIZE), ("--workers", WORKERS), ("--seed", SEED),
                        ("--resamples", RESAMPLES), ("--levels", MORRIS_LEVELS), ("--alpha", SIGNIFICANCE)):
        rows.append(("option", name, f"{_number(bound.low)} to {_number(bound.high)}", bound.unit, bound.reason))
    return pd.DataFrame(rows, columns=["input", "name", "bound", "unit", "why"])


# ----------------------------------------------------------------------------- memory and time

def available_memory_bytes() -> int | None:
    """Memory available to a new allocation now (Linux ``MemAvailable``), or None where unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, ValueError, OSError):
        return None


def format_bytes(n_bytes: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n_bytes >= size:
            return f"{n_bytes / size:.3g} {unit}"
    return f"{int(n_bytes)} bytes"


def format_duration(seconds: float) -> str:
    for unit, size in (("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= size:
            return f"{seconds / size:.2g} {unit}"
    return f"{seconds:.2g} s"


def check_memory(need_bytes: float, what: str, available: int | None = None) -> None:
    """Refuse a request that needs more memory than is available now, saying how much it needs."""
    available = available_memory_bytes() if available is None else available
    if available is not None and need_bytes > available:
        raise DoeInputError(f"{what} would need about {format_bytes(need_bytes)} of memory; "
                            f"{format_bytes(available)} is available")
