"""Benchmark: seat designs over drawn occupants (``doe run --occupants``), not part of the test suite.

occupants
    ``run_design(50 seat designs, floor_psd="EM6", occupants=10 000 drawn from ansur2_male)``: the run's own
    metrics, the 500 000 occupant-seat evaluations and the per-run statistics, with the run folder written
    (runs.csv, occupants.parquet). Goal: under 10 s on 2 cores.
table
    The per-occupant table of 1 million rows (100 designs x 10 000 occupants) written to the run folder as
    Parquet (:meth:`doe.experiment.occupants.OccupantStage.write`). Goal: under 3 s.

Prints the figures, and as its last line a JSON object. Timings are wall-clock on a shared machine: repeat
and take the fastest.

Usage: ``python benchmarks/bench_robust.py [--designs N] [--occupants N] [--repeat R] [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from doe.experiment.occupants import OccupantStage, draw_occupants
from doe.experiment.run import run_design
from doe.experiment.setup import make_setup
from doe.io import OutputFolder
from doe.response.spectra import named_spectrum
from _timing import best_of, peak_rss_mib  # benchmarks/_timing.py


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=50)
    parser.add_argument("--occupants", type=int, default=10_000)
    parser.add_argument("--table-rows", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="small sizes, one run each: a smoke test")
    args = parser.parse_args()
    if args.quick:
        args.designs, args.occupants, args.table_rows, args.repeat = 5, 200, 10_000, 1
    rng = np.random.default_rng(1)
    seats = pd.DataFrame({"RunOrder": np.arange(1, args.designs + 1),
                          "seat_k_N_m": np.round(rng.uniform(2e4, 1.5e5, args.designs), 1),
                          "seat_c_N_s_m": np.round(rng.uniform(200.0, 2000.0, args.designs), 1)})
    occupants = draw_occupants(f"ansur2_male:{args.occupants}", seed=1)
    run_design(seats.iloc[:2], floor_psd="EM6", occupants=draw_occupants("ansur2_male:4", seed=1),
               executor="serial", progress=False)  # compiled kernels and imports outside the timing
    root = Path(tempfile.mkdtemp(prefix="bench_robust_"))
    try:
        def occupant_run():
            out = root / "run"
            shutil.rmtree(out, ignore_errors=True)
            return run_design(seats, out, floor_psd="EM6", occupants=occupants, executor="serial", progress=False)

        timing = best_of(args.repeat, occupant_run)
        pairs = args.designs * args.occupants
        frame = timing.result
        print(f"occupants: {args.designs} seat designs x {args.occupants:,} occupants ({pairs:,} evaluations) in "
              f"{timing.wall_s:.3f} s, {timing.cpu_s:.3f} s CPU over all threads "
              f"({pairs / timing.wall_s:,.0f} evaluations/s; goal: under 10 s); SEAT p95 "
              f"{frame['seat_value_p95'].min():.3f}-{frame['seat_value_p95'].max():.3f}")

        designs = max(1, args.table_rows // args.occupants)
        wide = pd.concat([seats] * (designs // len(seats) + 1), ignore_index=True).iloc[:designs]
        wide["RunOrder"] = np.arange(1, designs + 1)
        stage = OccupantStage.prepare(occupants, wide, _seats(wide), named_spectrum("EM6"), make_setup())
        _, table = stage.evaluate(wide, named_spectrum("EM6"), 0.5, 20.0)

        def write_table():
            out = root / "table"
            shutil.rmtree(out, ignore_errors=True)
            with OutputFolder(out, "doe run") as folder:
                stage.write(folder, table)
            return out

        written = best_of(args.repeat, write_table)
        files = sorted(p.name for p in written.result.iterdir() if p.name.startswith("occupants"))
        size = sum((written.result / name).stat().st_size for name in files) / 2 ** 20
        print(f"table: {len(table):,} rows x {table.shape[1]} columns written as {', '.join(files)} "
              f"({size:.1f} MiB) in {written.wall_s:.3f} s (goal: under 3 s)")
        load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
        print(json.dumps({"designs": args.designs, "occupants": args.occupants, "evaluations": pairs,
                          "occupants_run_s": round(timing.wall_s, 3), "occupants_run_cpu_s": round(timing.cpu_s, 3),
                          "table_rows": len(table), "table_write_s": round(written.wall_s, 3),
                          "load_average": load, "peak_rss_mib": round(peak_rss_mib(), 1)}))
    finally:
        shutil.rmtree(root, ignore_errors=True)


def _seats(sheet):
    from doe.experiment.apply import apply_seat_factors

    return apply_seat_factors(sheet)


if __name__ == "__main__":
    main()
