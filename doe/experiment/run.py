"""The study runner: worksheet -> bodies (apply_factors) -> metrics, in chunks, on any executor, resumable.

:func:`run_design` returns one results table, the worksheet's columns then one
column per metric (:data:`RESULT_COLUMNS`, and the seat's
:data:`doe.response.seat.SEAT_METRIC_COLUMNS` with a floor spectrum), and with ``out`` writes it there
atomically (``runs.csv``, or ``runs.parquet`` for large runs) beside a
``manifest.json``.

Chunks. The rows are cut into chunks of ``chunk_size``; each chunk's metrics
are computed by an executor -- in this process (``"serial"``), in local
processes (``"processes"``, :class:`concurrent.futures.ProcessPoolExecutor`),
or by any :class:`concurrent.futures.Executor` given, for example a Dask
client's ``client.get_executor()``. Workers get arrays and return arrays; only
this process touches the file system, so a remote cluster needs no shared disk.

Resume. With ``out``, each chunk's result is written to ``out/chunks/`` as it
completes (atomically, :class:`doe.chunks.ChunkStore`). The run is identified
by a key, a hash of the worksheet and of every option that changes a number
(not the executor or the worker count); a rerun with the same key computes
only the missing chunks and ends with the same bytes in ``runs.csv`` as an
uninterrupted run. Chunks of a different key are refused (``restart=True``
discards them). The chunk files are removed once the results are written.
``chunks`` alone (no ``out``) keeps resumable chunks in that folder for a
caller that writes its own results (``doe sensitivity``).

The output folder is an :class:`doe.io.OutputFolder` owned by ``doe run``:
every option is validated, and the folder checked, before anything is
written; a rerun with ``--format csv`` removes the ``runs.parquet`` of an
earlier run, and files of other commands are refused unless ``force``.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import hashlib
import json
import os
import time
from pathlib import Path

import numpy as np
import pandas as pd

from .. import __version__
from ..chunks import ChunkStore, run_key
from ..csvfile import read_csv_checked, read_parquet_checked
from ..inputs import check_input_file, load_json, read_input_bytes
from ..limits import INPUT_TABLE_BYTES
from ..errors import DoeInputError
from .apply import apply_seat_factors
from .factors import SEAT_FACTORS
from .setup import SETUP_FIELDS, Setup, as_setup
from .specstore import find_spec
from .occupants import PAIR_PREFIX, OccupantStage, occupant_seat_metrics
from ..model.body import BodyModel
from ..io import OutputFolder, check_output_folder, check_parquet, file_sha256, prefer_parquet
from ..limits import CHUNK_SIZE, WORKERS
from ..parallel import process_pool
from ..response.exposure import spectral_a_w
from ..response.metrics import FLAG_COLUMNS, METRIC_COLUMNS
from ..response.seat import SEAT_METRIC_COLUMNS, SeatModel
from ..response.spectra import NAMED_SPECTRA, floor_spectrum
from ..progress import kernels_need_compiling, phase, progress_bar
from ..provenance import base_manifest

#: Columns the runner adds to the worksheet: the metrics, then their flags.
RESULT_COLUMNS = METRIC_COLUMNS + FLAG_COLUMNS
EXECUTORS = ("auto", "serial", "processes")
RESULT_FORMATS = ("auto", "csv", "parquet")
DEFAULT_CHUNK_ROWS = 8192
CHUNKS_DIR = "chunks"


def read_worksheet(source, spec=None) -> pd.DataFrame:
    """A design worksheet from a DataFrame, a CSV or Parquet path, or ``"-"`` (CSV on standard input).

    The design specification ``doe design`` writes (``--spec FILE``, or the
    ``<stem>.json`` beside ``--out <stem>.csv``) is attached as
    ``attrs["design_spec"]`` when the hash it records matches the CSV bytes:
    ``spec`` names it explicitly (a mismatch is an error), otherwise the file
    beside the CSV is used if it matches; a worksheet read from standard
    input is looked up in the store of piped specifications
    (:mod:`doe.experiment.specstore`).
    """
    if isinstance(source, pd.DataFrame):
        return source
    text_source = str(source)
    data = None
    try:
        if text_source == "-":
            data = read_input_bytes("-", "standard input", "design table", INPUT_TABLE_BYTES)
            if not data.strip():
                raise DoeInputError("standard input is empty: expected a design CSV (doe design ... | doe run -)")
            sheet = read_csv_checked(data, "standard input", "design table")
            piped = find_spec(data)  # kept by `doe design` when it wrote this worksheet to a pipe
            if piped is not None and spec is None:
                sheet.attrs["design_spec"] = piped
        else:
            path = Path(text_source)
            check_input_file(path, f"design file {text_source!r}", "design table", INPUT_TABLE_BYTES)
            if path.suffix == ".parquet":
                sheet = read_parquet_checked(path, text_source, "design table")
            else:
                data = read_input_bytes(path, text_source, "design table", INPUT_TABLE_BYTES)
                sheet = read_csv_checked(data, text_source, "design table")
    except (ImportError, OSError, ValueError) as exc:
        if isinstance(exc, DoeInputError):
            raise
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise DoeInputError(f"{text_source}: not a readable design table ({reason})") from None
    if len(sheet) == 0:
        raise DoeInputError(f"{text_source}: the design has a header but no runs")
    explicit = spec is not None
    spec_path = Path(spec) if explicit else (None if text_source == "-" else Path(text_source).with_suffix(".json"))
    if data is not None and spec_path is not None and (explicit or spec_path.is_file()):
        found = _matching_spec(spec_path, data)
        if found is not None:
            sheet.attrs["design_spec"] = found
        elif explicit:
            raise DoeInputError(f"design specification {str(spec_path)!r} is unreadable or belongs to another "
                                "worksheet (its worksheet_sha256 does not match the design)")
    return sheet


def _input_files(worksheet, spec) -> list[Path]:
    """The worksheet file and its specification (given, or the ``.json`` beside it): inputs, which the output
    folder may hold (``doe design --out DIR/design.csv`` then ``doe run DIR/design.csv --out DIR``)."""
    if isinstance(worksheet, pd.DataFrame) or str(worksheet) == "-":
        return [] if spec is None else [Path(spec)]
    return [Path(worksheet), Path(spec) if spec is not None else Path(str(worksheet)).with_suffix(".json")]


def _matching_spec(path: Path, data: bytes):
    """The JSON specification at ``path`` if it records the sha256 of ``data``, else None."""
    try:  # bounded in size and depth (doe.inputs): a 100 000-deep design.json is unreadable, not a traceback
        spec = load_json(read_input_bytes(path, str(path), "design specification"), str(path),
                         "design specification")
    except DoeInputError:
        return None
    if isinstance(spec, dict) and spec.get("worksheet_sha256") == hashlib.sha256(data).hexdigest():
        return spec
    return None


def _chunk_metrics(bodies, options: dict, seat=None, spectrum=None, occupant_bodies=None) -> dict:
    """Metrics of one chunk of bodies (runs in a worker): :func:`doe.response.metrics.model_metrics`, one
    block; with a floor spectrum also the seat's (:func:`doe.response.seat.seat_metrics`); with occupants,
    the chunk's seats with every occupant too (:func:`doe.experiment.occupants.occupant_seat_metrics`, named
    with :data:`doe.experiment.occupants.PAIR_PREFIX`)."""
    from ..response.metrics import model_metrics

    values = model_metrics(bodies, chunk_size=max(1, bodies.n_bodies), **options)
    if spectrum is not None:
        from ..response.seat import seat_metrics

        values.update(seat_metrics(bodies, seat, spectrum, options["fmin_hz"], options["fmax_hz"],
                                   options["backend"]))
    if occupant_bodies is not None:
        pairs = occupant_seat_metrics(occupant_bodies, seat, spectrum, options["fmin_hz"], options["fmax_hz"],
                                      options["backend"])
        values.update({PAIR_PREFIX + name: array for name, array in pairs.items()})
    return values


def worksheet_hash(sheet: pd.DataFrame) -> str:
    """sha256 of a worksheet's column names, dtypes and values (row order included)."""
    digest = hashlib.sha256()
    digest.update(json.dumps([[str(c), str(t)] for c, t in sheet.dtypes.items()]).encode())
    digest.update(pd.util.hash_pandas_object(sheet, index=False).to_numpy().tobytes())
    return digest.hexdigest()


def _resolve_executor(executor, n_pending: int, workers):
    """(executor, owned, name): ``owned`` executors are shut down by the runner."""
    if isinstance(executor, cf.Executor):
        return executor, False, type(executor).__name__
    if executor not in EXECUTORS:
        raise DoeInputError(f"executor {executor!r}: choose one of {', '.join(EXECUTORS)} or pass a "
                            "concurrent.futures.Executor")
    cpus = os.cpu_count() or 1
    if executor == "auto":
        executor = "processes" if n_pending > 1 and (workers or cpus) > 1 else "serial"
    if executor == "serial" or n_pending == 0:
        return None, False, "serial"
    count = int(workers or min(cpus, n_pending))
    return process_pool(count), True, f"processes({count})"


@dataclasses.dataclass(frozen=True)
class Execution:
    """How a run is executed, which changes no number (except ``chunk_size``, which fixes the chunk
    boundaries and so is part of the run key).

    chunk_size : int
        Rows per chunk.
    executor : {"auto", "serial", "processes"} or concurrent.futures.Executor
        ``auto``: local processes when there is more than one chunk to compute.
    workers : int, optional
        Processes for ``"processes"`` (default: one per CPU, at most one per chunk).
    progress : bool, optional
        tqdm bar on stderr; default when there are many chunks or stderr is a terminal.
    results_format : {"auto", "csv", "parquet"}
        ``auto``: Parquet from :data:`doe.io.PARQUET_MIN_ROWS` rows when pyarrow is installed, else CSV.
    """

    chunk_size: int = DEFAULT_CHUNK_ROWS
    executor: object = "auto"
    workers: int | None = None
    progress: bool | None = None
    results_format: str = "auto"

    def __post_init__(self):
        object.__setattr__(self, "chunk_size", CHUNK_SIZE.check(self.chunk_size, "chunk_size"))
        if self.workers is not None:
            object.__setattr__(self, "workers", WORKERS.check(self.workers, "workers"))
        if self.results_format not in RESULT_FORMATS:
            raise DoeInputError(f"results format {self.results_format!r}: choose one of {', '.join(RESULT_FORMATS)}")
        if self.results_format == "parquet":
            check_parquet("--results-format parquet")
        if not isinstance(self.executor, cf.Executor) and self.executor not in EXECUTORS:
            raise DoeInputError(f"executor {self.executor!r}: choose one of {', '.join(EXECUTORS)} or pass a "
                                "concurrent.futures.Executor")


EXECUTION_FIELDS = tuple(f.name for f in dataclasses.fields(Execution))


def split_run_keywords(keywords: dict) -> tuple[dict, dict, list]:
    """(setup options, execution options, the other names) of loose keywords: the
    :data:`doe.experiment.setup.SETUP_FIELDS` and the :data:`EXECUTION_FIELDS`; the other names sorted,
    for the caller to refuse."""
    setup_keys = {k: v for k, v in keywords.items() if k in SETUP_FIELDS}
    execution_keys = {k: v for k, v in keywords.items() if k in EXECUTION_FIELDS}
    return setup_keys, execution_keys, sorted(set(keywords) - set(setup_keys) - set(execution_keys))


def as_execution(execution: Execution | None = None, **keywords) -> Execution:
    """``execution`` as is (with no keywords), or one made from its fields as keywords; both is refused
    (the twin of :func:`doe.experiment.setup.as_setup`)."""
    if execution is None:
        return Execution(**keywords)
    if keywords:
        raise DoeInputError(f"give either execution= or the execution options ({', '.join(sorted(keywords))}), "
                            "not both")
    return execution


def run_design(worksheet, out=None, *, setup: Setup | None = None, execution: Execution | None = None, spec=None,
               floor_psd=None, restart: bool = False, force: bool = False, chunks=None,
               chunk_record: dict | None = None, occupants=None, **keywords) -> pd.DataFrame:
    """Evaluate every design point of ``worksheet``; returns the worksheet plus :data:`RESULT_COLUMNS`.

    Parameters
    ----------
    worksheet : DataFrame, path or "-"
        The design (:func:`read_worksheet`), factor columns in natural units.
    out : path, optional
        Output folder: ``runs.csv`` / ``runs.parquet``, ``manifest.json``, and
        ``chunks/`` while the run is in progress (module docstring).
    setup : Setup, optional
        Which bodies are computed and how (:class:`doe.experiment.setup.Setup`: model, preset, axes,
        units, subjects, reference subject, mass rule, band, grid, backend), recorded whole in the
        manifest and the run key. A preset's factors go under the design's
        (:meth:`doe.experiment.presets.Preset.worksheet`); ``runs.csv`` keeps the design's own columns.
    execution : Execution, optional
        Chunking, executor, workers, progress and results format (:class:`Execution`).
    **keywords
        Instead of ``setup`` / ``execution``: their fields as keywords (``units="si"``,
        ``preset="calibrated"``, ``executor="serial"``, ...), sorted by :func:`split_run_keywords`.
        Giving ``setup`` and setup keywords together is refused.
    spec : path, optional
        The design specification JSON to record (:func:`read_worksheet`).
    floor_psd : str, path or FloorSpectrum, optional
        Floor vibration spectrum (:func:`doe.response.spectra.floor_spectrum`: a named input
        spectral class such as ``"EM6"``, or a CSV of frequency and PSD). With it, each run's
        seat (the seat factors of the worksheet, :func:`doe.experiment.apply.apply_seat_factors`;
        rigid without them) gets :data:`doe.response.seat.SEAT_METRIC_COLUMNS` too. A worksheet
        with seat factors needs it.
    restart : bool
        Discard chunks left by an interrupted run of a different design instead of refusing.
    force : bool
        Write into ``out`` even if it holds files that ``doe run`` did not write (files of other names are left
        alone; a file of the name of one of its outputs is replaced).
    chunks : path, optional
        Without ``out``: a folder for resumable chunks, kept after the run (the caller removes it).
    chunk_record : dict, optional
        More fields for the chunk folder's tag (:class:`doe.chunks.ChunkStore`).
    occupants : doe.experiment.occupants.Occupants, optional
        Evaluate every row's seat over these occupants too (:mod:`doe.experiment.occupants`): per-run
        statistics of each seat metric in the results, the per-occupant table beside them.
    """
    started = time.perf_counter()
    # Every option first, before the worksheet is read or anything is written.
    setup_keys, execution_keys, unknown = split_run_keywords(keywords)
    if unknown:
        raise DoeInputError(f"run_design: unknown option {unknown[0]!r}; setup options: {', '.join(SETUP_FIELDS)}; "
                            f"execution options: {', '.join(EXECUTION_FIELDS)}")
    setup = as_setup(setup, **setup_keys)
    execution = as_execution(execution, **execution_keys)
    folder = None if out is None else OutputFolder(out, "doe run", force=force, inputs=_input_files(worksheet, spec))
    if out is None and chunks is not None:
        check_output_folder(chunks, "chunks")
    sheet = read_worksheet(worksheet, spec)
    seats = apply_seat_factors(sheet)
    spectrum = None if floor_psd is None else floor_spectrum(floor_psd)
    if seats is not None and spectrum is None:
        present = [c for c in SEAT_FACTORS if c in sheet.columns]
        raise DoeInputError(f"the worksheet has seat factors ({', '.join(present)}) but no floor spectrum: give "
                            f"--floor-psd NAME|FILE (named: {', '.join(NAMED_SPECTRA)})")
    columns = RESULT_COLUMNS + (SEAT_METRIC_COLUMNS if spectrum is not None else ())
    clash = [c for c in columns if c in sheet.columns]
    if clash:
        raise DoeInputError(f"the worksheet already has result column {clash[0]!r}; give the design alone")
    bodies = setup.apply(sheet)  # a preset's mass fractions follow each row's reference subject there
    if spectrum is not None and not isinstance(bodies, BodyModel):
        raise DoeInputError(f"--floor-psd: seat metrics need a chain body model; model {setup.model} is not a chain")
    stage = None if occupants is None else OccupantStage.prepare(occupants, sheet, seats, spectrum, setup)
    if spectrum is not None and seats is None:
        seats = SeatModel.from_values(seat_k_N_m=np.full(len(sheet), np.inf))
    applied = time.perf_counter()
    metric_options = setup.metric_options
    # With occupants a chunk holds at most PAIRS_PER_CHUNK (run, occupant) pairs: its size is in the run key.
    chunk_size = execution.chunk_size if stage is None else stage.runs_per_chunk(execution.chunk_size)
    options = {"setup": setup.record(), "chunk_size": chunk_size, "doe_version": __version__}
    if spectrum is not None:
        options["floor_psd"] = spectrum.identity
    if stage is not None:
        options["occupants"] = stage.occupants.identity
    sheet_hash = worksheet_hash(sheet)
    key = run_key(worksheet=sheet_hash, options=options)
    n = len(sheet)
    bounds = [(start, min(n, start + chunk_size)) for start in range(0, n, chunk_size)]
    chunk_folder = folder.claim(CHUNKS_DIR) if folder is not None else chunks
    record = dict(chunk_record or {}, **({"output_owner": folder.owner} if folder is not None else {}))
    store = None if chunk_folder is None else ChunkStore(chunk_folder, key, len(bounds), restart, record=record)
    stored = columns + (() if stage is None else tuple(PAIR_PREFIX + name for name in SEAT_METRIC_COLUMNS))
    results = [store.load(i, stop - start) if store else None for i, (start, stop) in enumerate(bounds)]
    results = [None if r is None or any(name not in r for name in stored) else r for r in results]
    pending = [i for i, r in enumerate(results) if r is None]
    resumed = len(bounds) - len(pending)
    pool, owned, executor_name = _resolve_executor(execution.executor, len(pending), execution.workers)

    def finish(index, values):
        results[index] = {name: np.asarray(values[name]) for name in stored}
        if store:
            store.save(index, results[index], len(results[index][columns[0]]))

    def arrays(index):
        start, stop = bounds[index]
        return (bodies.take(slice(start, stop)), metric_options,
                None if spectrum is None else seats.take(slice(start, stop)), spectrum,
                None if stage is None else stage.bodies)

    if owned:
        phase(f"starting {executor_name.removeprefix('processes(').rstrip(')')} worker processes")
    phase(f"computing {n} runs in {len(bounds)} chunk(s)" + (f", {resumed} resumed" if resumed else "")
          + ("; the first run after an install compiles the numba kernels first (about half a minute, once)"
             if pending and kernels_need_compiling(setup.backend) else ""))
    bar = progress_bar(len(pending), execution.progress)
    try:
        if pool is None:
            for i in pending:
                finish(i, _chunk_metrics(*arrays(i)))
                bar.update()
        else:
            futures = {pool.submit(_chunk_metrics, *arrays(i)): i for i in pending}
            try:
                for future in cf.as_completed(futures):
                    finish(futures[future], future.result())
                    bar.update()
            except BaseException:
                # Keep what finished before the failure, so that a rerun resumes from it.
                for future, i in futures.items():
                    if not future.cancel() and future.done() and results[i] is None \
                            and not future.cancelled() and future.exception() is None:
                        finish(i, future.result())
                raise
    except DoeInputError:
        if folder is not None:
            folder.abandon()  # a refusal, not an interruption: nothing to resume from
        raise
    finally:
        bar.close()
        if owned:
            pool.shutdown(wait=True, cancel_futures=True)
    computed = time.perf_counter()

    frame = sheet.copy()
    for name in columns:
        frame[name] = np.concatenate([r[name] for r in results])
    if stage is not None:
        frame, occupant_table = stage.summarise(frame, {name: np.concatenate([r[PAIR_PREFIX + name] for r in results])
                                                        for name in SEAT_METRIC_COLUMNS})
    if folder is not None:
        with folder:
            if stage is not None:
                stage.write(folder, occupant_table, execution.results_format)
            use_parquet = execution.results_format == "parquet" or (execution.results_format == "auto"
                                                                     and prefer_parquet(n))
            name = "runs.parquet" if use_parquet else "runs.csv"
            phase(f"writing {name} ({n} rows) and manifest.json")
            target = folder.write_table(name, frame)
            spec = sheet.attrs.get("design_spec")
            folder.manifest.update(base_manifest(
                command="doe run",
                design={"spec": spec, "seed": (spec or {}).get("seed"), "worksheet_sha256": sheet_hash,
                        "n_runs": n, "columns": [str(c) for c in sheet.columns]},
                options=options, setup=setup.record(), run_key=key, model_presets=bodies.presets,
                reference_subjects=sorted(set(bodies.labels)),
                results={"file": name, "sha256": file_sha256(target), "metric_columns": list(columns)},
                floor_spectrum=None if spectrum is None else {
                    "name": spectrum.name, "source": spectrum.source,
                    "floor_a_w_m_s2": float(spectral_a_w(spectrum.freq_hz, spectrum.psd_m2_s4_hz))},
                execution={"executor": executor_name, "chunks": len(bounds), "chunks_resumed": resumed},
                timings_s={"apply_factors": round(applied - started, 3), "metrics": round(computed - applied, 3),
                           "total": round(time.perf_counter() - started, 3)},
            ))
    return frame
