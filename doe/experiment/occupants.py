"""Occupants as noise: every seat design of a worksheet evaluated over the same N occupants.

``doe run DESIGN --floor-psd SPEC --occupants SOURCE:N [--seed S]``. The N
occupants are drawn once (common random numbers: every run sees the same
people) from

- a survey of the population sampler: a shipped moments file by name
  (``ansur2_male``) or a moments file path (:mod:`doe.uncertainty.moments_file`),
  sampled by :func:`doe.uncertainty.population.sample_persons` (persons with a
  non-positive semi-axis resampled) with ``numpy.random.default_rng(seed)``;
- a CSV of people: the anthropometry (``mass_kg`` and every Table 2 dimension
  column, :data:`doe.model.anthropometry.DIMENSION_COLUMNS`), or body masses
  alone (a column ``body_mass`` or ``mass_kg``, kg); N of its rows, all of them
  when N is the row count, else N drawn without replacement with the seed.

Each occupant's body is built exactly as ``doe run`` builds a one-row design at
that body (:func:`doe.experiment.apply.apply_factors`): an anthropometric
occupant is a subject of a subjects table with derived semi-axes (Table 3),
so ``subject=<occupant>`` with ``--subjects`` that table and ``--axes derived``;
a body mass alone is the reference subject at ``body_mass`` (the run's mass
rule). Every design row's seat (:func:`doe.experiment.apply.apply_seat_factors`)
is evaluated with every occupant (:func:`doe.response.seat.seat_metrics`).

Per run, for every seat metric M of :data:`doe.response.seat.SEAT_METRIC_COLUMNS`:
``M_mean``, ``M_sd`` (ddof 1), ``M_p05``, ``M_p95`` (linear interpolation,
numpy's default) and ``M_sn``, Taguchi's smaller-the-better S/N
``-10 log10(mean(M^2))`` (:func:`doe.analysis.robust.signal_to_noise`).
The per-occupant table (:data:`OCCUPANTS_TABLE`): ``RunOrder``, ``occupant``
(1..N), the occupant's body mass and dimensions, and every seat metric.

The pairs are evaluated in the run's chunks (:func:`doe.experiment.run.run_design`), at most
:data:`PAIRS_PER_CHUNK` (run, occupant) pairs a chunk: on the run's executor (processes or a Dask
cluster) and resumable like every run (the chunks hold the pair metrics; the occupants are in the run key).
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import DoeInputError
from ..model.anthropometry import DIMENSION_COLUMNS
from ..response.seat import SEAT_METRIC_COLUMNS
from .factors import SEAT_FACTORS

#: Per-run statistics over the occupants, in column-name order (``<metric>_<statistic>``).
STATISTICS = ("mean", "sd", "p05", "p95", "sn")
#: Stem of the per-occupant table in the run folder (``.parquet``, or ``.csv`` below the Parquet size).
OCCUPANTS_TABLE = "occupants"
#: Bytes held per (run, occupant) pair: the table's columns, the paired body (3 x 4 floats) and seat (6
#: floats), and the metrics, with a factor of 2 for the copies pandas makes (an estimate, for refusing N).
BYTES_PER_PAIR_COLUMN = 16
#: (run, occupant) pairs in one chunk of ``doe run --occupants`` at most (:meth:`OccupantStage.runs_per_chunk`).
PAIRS_PER_CHUNK = 2 ** 18
#: Prefix of the pair metrics in a run's chunk files (``occupants__seat_value``, ...).
PAIR_PREFIX = "occupants__"
#: Age of a drawn occupant in the subjects table the bodies are built from: the model does not use age (only
#: the reference-subject choice does, and an occupant is its own subject); not written to any output.
_UNUSED_AGE_YEARS = 30.0


def statistic_columns() -> tuple[str, ...]:
    return tuple(f"{metric}_{statistic}" for metric in SEAT_METRIC_COLUMNS for statistic in STATISTICS)


@dataclass(frozen=True, eq=False)
class Occupants:
    """N occupants: ``people`` (``occupant`` 1..N, then ``mass_kg`` and the dimensions, or ``body_mass``)."""

    source: str
    kind: str  # "anthropometry" or "mass"
    people: pd.DataFrame
    seed: int

    @property
    def n(self) -> int:
        return len(self.people)

    @property
    def identity(self) -> dict:
        """What identifies the occupants in the run key and the manifest."""
        digest = hashlib.sha256(self.people.to_csv(index=False, float_format="%.17g").encode()).hexdigest()
        return {"source": self.source, "kind": self.kind, "n": self.n, "seed": self.seed, "sha256": digest}


def parse_source(text: str) -> tuple[str, int]:
    """``SOURCE:N`` -> (source, N); N a positive whole number (``1e4`` allowed)."""
    source, sep, count = str(text).rpartition(":")
    try:
        number = float(count.replace("_", ""))
    except ValueError:
        number = np.nan
    if not sep or not source.strip():
        raise DoeInputError(f"--occupants {text!r}: expected SOURCE:N, e.g. ansur2_male:1000")
    if not (np.isfinite(number) and number == int(number) and number >= 1):
        raise DoeInputError(f"--occupants {text!r}: N {count!r} must be a whole number of at least 1")
    return source.strip(), int(number)


def _is_moments_file(path: Path) -> bool:
    try:
        with path.open(encoding="utf-8", errors="replace") as handle:
            lines = [line for line in handle if line.strip() and not line.startswith("#")][:2]
    except OSError:
        return False
    return len(lines) == 2 and lines[0].split(",")[0].strip() == "row" and lines[1].split(",")[0].strip() == "mean"


def _people_csv(path: Path, n: int, rng: np.random.Generator, text: str) -> tuple[str, pd.DataFrame]:
    from ..csvfile import read_csv_checked

    raw = read_csv_checked(path, str(path), "occupants table")
    anthropometric = all(c in raw.columns for c in ("mass_kg",) + DIMENSION_COLUMNS)
    if anthropometric:
        kind, columns = "anthropometry", ["mass_kg", *DIMENSION_COLUMNS]
    elif "body_mass" in raw.columns or "mass_kg" in raw.columns:
        kind, columns = "mass", ["body_mass" if "body_mass" in raw.columns else "mass_kg"]
    else:
        raise DoeInputError(f"{path}: an occupants table needs a body_mass (or mass_kg) column, or mass_kg and "
                            f"every dimension column ({', '.join(DIMENSION_COLUMNS)})")
    for column in columns:
        values = pd.to_numeric(raw[column], errors="coerce").to_numpy(dtype=float)
        bad = ~(np.isfinite(values) & (values > 0))
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            raise DoeInputError(f"{path}: row {row + 1}, column {column}: value {raw[column].iloc[row]!r} is not a "
                                "positive number")
    if n > len(raw):
        raise DoeInputError(f"--occupants {text}: the table {path} has {len(raw)} people, fewer than N = {n}")
    rows = np.arange(len(raw)) if n == len(raw) else np.sort(rng.choice(len(raw), size=n, replace=False))
    people = raw.iloc[rows][columns].astype(float).reset_index(drop=True)
    if kind == "mass":
        people = people.rename(columns={columns[0]: "body_mass"})
    return kind, people


def check_memory(n_occupants: int, n_runs: int, n_columns: int) -> None:
    """Refuse N whose per-occupant table and paired models would need more than half this machine's memory."""
    need = int(n_occupants) * int(n_runs) * (n_columns + 20) * BYTES_PER_PAIR_COLUMN
    try:
        total = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not a POSIX system
        total = 8 * 2 ** 30
    if need > total // 2:
        raise DoeInputError(f"--occupants: {n_occupants:,} occupants x {n_runs:,} runs need about {need / 2 ** 30:.1f} "
                            f"GiB, more than half this machine's memory ({total / 2 ** 30:.1f} GiB); give fewer "
                            "occupants or split the design")


def draw_occupants(text: str, seed: int | None = None) -> Occupants:
    """The occupants of ``--occupants SOURCE:N`` (module docstring), drawn once with ``seed`` (default: drawn
    from the OS and recorded)."""
    from ..uncertainty.moments_file import read_moments, shipped_surveys
    from ..uncertainty.population import sample_persons
    from .designs.worksheet import resolve_seed

    source, n = parse_source(text)
    check_memory(n, 1, len(DIMENSION_COLUMNS) + 6)
    seed = resolve_seed(seed)
    rng = np.random.default_rng(seed)
    path = Path(source)
    if source in shipped_surveys() or (path.is_file() and _is_moments_file(path)):
        survey = read_moments(source)
        persons, _ = sample_persons(survey.model, n, rng)
        people = persons[["mass_kg", *DIMENSION_COLUMNS]] if all(c in persons for c in DIMENSION_COLUMNS) \
            else persons
        kind = "anthropometry"
    elif path.is_file():
        kind, people = _people_csv(path, n, rng, text)
    else:
        raise DoeInputError(f"--occupants {text}: {source!r} is neither a survey ({', '.join(shipped_surveys())}, "
                            "or a moments file) nor a CSV of people")
    people = people.reset_index(drop=True)
    people.insert(0, "occupant", np.arange(1, len(people) + 1))
    return Occupants(source, kind, people, seed)


def occupant_subjects(occupants: Occupants) -> pd.DataFrame:
    """The subjects table of anthropometric occupants (IDs ``O1`` ...; BMI from mass and standing height L1)."""
    people = occupants.people
    return pd.DataFrame({"subject": [f"O{i}" for i in people["occupant"]], "mass_kg": people["mass_kg"],
                         "age_years": _UNUSED_AGE_YEARS,
                         "bmi_kg_m2": people["mass_kg"] / (people["L1_cm"] / 100.0) ** 2,
                         **{c: people[c] for c in DIMENSION_COLUMNS}})


@dataclass(frozen=True, eq=False)
class OccupantStage:
    """The occupant evaluation of one run (:meth:`prepare` checks, :meth:`evaluate` computes)."""

    occupants: Occupants
    bodies: object
    seats: object

    @classmethod
    def prepare(cls, occupants: Occupants, sheet: pd.DataFrame, seats, spectrum, setup) -> "OccupantStage":
        """Check the design and build the occupants' bodies under ``setup`` (:class:`doe.experiment.setup.Setup`),
        before anything is computed or written. Occupants of anthropometry are built from their own
        dimensions (derived semi-axes, Table 3: a preset fitted under the published axes is refused, as
        ``doe population`` refuses it); occupants given by body mass are the setup's reference subject
        brought to each mass by its mass rule, as ``doe run`` builds a one-row design."""
        from ..model.body import BodyModel
        from .apply import factor_columns

        if spectrum is None:
            raise DoeInputError("--occupants evaluates seats: give --floor-psd NAME|FILE")
        if seats is None:
            raise DoeInputError(f"--occupants: the design has no seat factors ({', '.join(SEAT_FACTORS)}); the "
                                "occupants are the noise of an inner array of seat designs")
        body_factors = [name for name in factor_columns(sheet) if name not in SEAT_FACTORS]
        if body_factors:
            raise DoeInputError(f"--occupants: the design's factor {body_factors[0]} would change the occupants' "
                                "bodies; with --occupants a design holds seat factors only")
        check_no_clash(sheet)
        check_memory(occupants.n, len(sheet), len(occupants.people.columns) + len(SEAT_METRIC_COLUMNS) + 1)
        if occupants.kind == "anthropometry":
            people = occupant_subjects(occupants)
            worksheet = pd.DataFrame({"subject": people["subject"]})
            setup = setup.replace(subjects=people, axes="derived", subject=None, age_group=None, weight_class=None)
        else:
            worksheet = pd.DataFrame({"body_mass": occupants.people["body_mass"].to_numpy()})
        bodies = setup.apply(worksheet)
        if not isinstance(bodies, BodyModel):
            raise DoeInputError(f"--occupants: seat metrics need a chain body model; model {setup.model} is not a "
                                "chain")
        return cls(occupants, bodies, seats)

    def runs_per_chunk(self, chunk_size: int) -> int:
        """Runs per chunk of a run with these occupants: at most :data:`PAIRS_PER_CHUNK` (run, occupant)
        pairs a chunk, so that a chunk's memory does not grow with N (and an interrupted run resumes from its
        finished chunks)."""
        return max(1, min(int(chunk_size), PAIRS_PER_CHUNK // self.occupants.n))

    def evaluate(self, frame: pd.DataFrame, spectrum, fmin_hz: float, fmax_hz: float, backend: str = "auto"):
        """(frame with the per-run statistics, per-occupant table), rows of both in the order of ``frame``:
        the seats of every row of ``frame`` over every occupant at once (``doe run`` evaluates them chunk by
        chunk, :func:`occupant_seat_metrics`, and summarises them with :meth:`summarise`)."""
        return self.summarise(frame, occupant_seat_metrics(self.bodies, self.seats, spectrum, fmin_hz, fmax_hz,
                                                           backend))

    def summarise(self, frame: pd.DataFrame, values: dict) -> tuple[pd.DataFrame, pd.DataFrame]:
        """The per-run statistics (module docstring) and the per-occupant table of the pair metrics
        ``values`` (:func:`occupant_seat_metrics` of the seats of ``frame``'s rows, in its order)."""
        n_runs, n = len(frame), self.occupants.n
        run_index = np.repeat(np.arange(n_runs), n)
        frame = frame.copy()
        for metric in SEAT_METRIC_COLUMNS:
            y = np.asarray(values[metric]).reshape(n_runs, n)
            frame[f"{metric}_mean"] = y.mean(axis=1)
            frame[f"{metric}_sd"] = y.std(axis=1, ddof=1) if n > 1 else np.nan
            frame[f"{metric}_p05"], frame[f"{metric}_p95"] = np.percentile(y, [5.0, 95.0], axis=1)
            frame[f"{metric}_sn"] = -10.0 * np.log10(np.mean(y ** 2, axis=1))
        people = self.occupants.people
        table = {"RunOrder": (frame["RunOrder"].to_numpy()[run_index] if "RunOrder" in frame.columns
                              else run_index + 1)}
        for column in people.columns:
            table[column] = np.tile(people[column].to_numpy(), n_runs)
        table.update({metric: np.asarray(values[metric]) for metric in SEAT_METRIC_COLUMNS})
        return frame, pd.DataFrame(table)

    def write(self, folder, table: pd.DataFrame, results_format: str = "auto") -> None:
        """The per-occupant table into the run folder (Parquet from :data:`doe.io.PARQUET_MIN_ROWS` rows, as
        ``runs``), and the occupants in the manifest."""
        from ..io import prefer_parquet

        parquet = results_format == "parquet" or (results_format == "auto" and prefer_parquet(len(table)))
        name = f"{OCCUPANTS_TABLE}.{'parquet' if parquet else 'csv'}"
        folder.write_table(name, table)
        folder.manifest["occupants"] = dict(self.occupants.identity, file=name)


def occupant_seat_metrics(occupant_bodies, seats, spectrum, fmin_hz: float, fmax_hz: float,
                          backend: str = "auto") -> dict[str, np.ndarray]:
    """Seat metrics (:func:`doe.response.seat.seat_metrics`) of every seat of ``seats`` with every occupant
    body of ``occupant_bodies``, seat-major: entry ``i * N + j`` is seat ``i`` with occupant ``j``."""
    from ..response.seat import seat_metrics

    n_seats, n = seats.n_seats, occupant_bodies.n_bodies
    return seat_metrics(occupant_bodies.take(np.tile(np.arange(n), n_seats)),
                        seats.take(np.repeat(np.arange(n_seats), n)), spectrum, fmin_hz, fmax_hz, backend)


def check_no_clash(sheet: pd.DataFrame) -> None:
    """Refuse a worksheet that already holds a column the occupant stage adds."""
    clash = [c for c in statistic_columns() if c in sheet.columns]
    if clash:
        raise DoeInputError(f"the worksheet already has result column {clash[0]!r}; give the design alone")


__all__ = ["OCCUPANTS_TABLE", "OccupantStage", "Occupants", "STATISTICS", "check_memory",
           "draw_occupants", "occupant_subjects", "parse_source", "statistic_columns"]
