"""Benchmark of the biodynamic solver (not part of the test suite).

Random designs around the paper's nine subjects (each a subject's m, k, c times
independent log-normal factors, sigma 0.2) are run through

1. :func:`doe.response.frf.frequency_response`: STHT, AM and DPMI of 100 000 designs at
   400 frequencies (0.5-20 Hz), in blocks of designs that reuse one output
   buffer; a *point* is one design at one frequency, all three responses; measured against
   the plain C loop of the same recursion (``benchmarks/chain_reference.c``, compiled at run
   time by ``benchmarks/_c_reference.py`` with ``gcc -O3 -march=native -ffast-math -fopenmp``;
   skipped with a note without a C compiler), on all cores and on one thread, the four runs
   alternating so that both meet the same load, best of ``--repeat``; the ratio kernel / C is
   printed (issue 24: goal at least 1.0 on both);
2. a naive baseline on a small subset: a Python loop calling
   ``numpy.linalg.solve`` on ``(-w^2 M + j w C + K) X = F`` (eq. 1 matrices)
   per design and frequency;
3. :func:`doe.response.metrics.compute_metrics` on 1 000 000 designs, generated and
   solved block by block so memory does not grow with the number of designs.

Prints points/s, designs/s, the speed-up and the peak resident memory; the
last line is one JSON object ``{"frf_points_per_s", "naive_points_per_s",
"speedup", "metrics_designs_per_s", "metrics_cpu_s", "frf_one_thread_points_per_s", "c_points_per_s",
"ratio_to_c_all_cores", "ratio_to_c_one_thread", "peak_rss_mib"}``. Timings are wall-clock
on a shared machine: each timed stage runs ``--repeat`` times and the best is
reported.

Usage: ``python benchmarks/bench_frf.py [--designs N] [--frf-designs N] [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from doe.response._chain import resolve_backend
from doe.model.body import body_models
from doe.response.frf import FrequencyResponse, frequency_response
from doe.response.metrics import compute_metrics
from doe.response.modes import chain_matrices
import _c_reference  # benchmarks/_c_reference.py
from _timing import best_of, peak_rss_mib  # benchmarks/_timing.py

FREQ_HZ = np.linspace(0.5, 20.0, 400)
#: Designs per block: bounds memory whatever the number of designs.
FRF_BLOCK = 8192
METRICS_BLOCK = 250_000


def random_designs(n: int, rng: np.random.Generator):
    """``n`` chains: a random paper subject's m, k, c times log-normal factors (sigma 0.2)."""
    reference = body_models()
    subject = rng.integers(0, reference.n_bodies, n)
    factors = rng.lognormal(0.0, 0.2, (3, n, reference.n_masses))
    return (reference.mass_kg[subject] * factors[0], reference.stiffness_N_m[subject] * factors[1],
            reference.damping_N_s_m[subject] * factors[2])


def frf_throughput(m, k, c, repeat: int) -> dict:
    """Points/s of the kernel and of the C reference loop, on all cores and on one thread, same run.

    The four runs alternate (kernel, C; all cores, one thread) ``repeat`` times and each keeps its
    best, so that the load of a shared machine falls on both alike; both fill reused output
    buffers block after block. Returns ``{("kernel" | "c", "all" | "one"): points/s}``; no "c"
    entries when the C reference does not build (the reason is printed).
    """
    import numba

    n = m.shape[0]
    block = min(FRF_BLOCK, n)
    buffers = FrequencyResponse(FREQ_HZ, *(np.empty((block, FREQ_HZ.size), dtype=complex) for _ in range(3)))
    omega = 2.0 * np.pi * FREQ_HZ
    blocks = [slice(start, min(n, start + block)) for start in range(0, n, block)]

    def kernel():
        for rows in blocks:
            out = buffers if rows.stop - rows.start == block else None
            frequency_response(m[rows], k[rows], c[rows], FREQ_HZ, out=out)

    reference = _c_reference.load()
    if reference is None:
        print(f"C reference skipped: {_c_reference.SKIPPED}")

    def c_loop():
        for rows in blocks:
            size = rows.stop - rows.start
            arrays = (buffers.stht, buffers.apparent_mass_kg, buffers.dpmi_N_s_m)
            out = arrays if size == block else tuple(np.empty((size, FREQ_HZ.size), dtype=complex) for _ in range(3))
            reference.frf(m[rows], k[rows], c[rows], omega, *out)

    # Compile, and touch the buffer's pages, outside the timing.
    frequency_response(m[:block], k[:block], c[:block], FREQ_HZ, out=buffers)
    runs = {("kernel", "all"): kernel, ("kernel", "one"): kernel}
    if reference is not None:
        c_loop()
        runs.update({("c", "all"): c_loop, ("c", "one"): c_loop})
    all_threads = numba.config.NUMBA_NUM_THREADS
    best = dict.fromkeys(runs, float("inf"))
    try:
        for _ in range(max(1, repeat)):
            for threads in ("all", "one"):
                numba.set_num_threads(all_threads if threads == "all" else 1)
                if reference is not None:
                    reference.set_threads(None if threads == "all" else 1)
                for which in ("kernel", "c"):
                    if (which, threads) in runs:
                        best[which, threads] = min(best[which, threads], best_of(1, runs[which, threads]).wall_s)
    finally:
        numba.set_num_threads(all_threads)
        if reference is not None:
            reference.set_threads(None)
    return {key: n * FREQ_HZ.size / seconds for key, seconds in best.items()}


def naive_throughput(m, k, c) -> float:
    """Points/s of a per-design, per-frequency dense complex solve built from eq. (1)."""
    mass, damping, stiffness = chain_matrices(m, k, c)
    n, n_masses = m.shape
    start = time.perf_counter()
    for d in range(n):
        for f in FREQ_HZ:
            w = 2.0 * np.pi * f
            z_seat = k[d, -1] + 1j * w * c[d, -1]
            force = np.zeros(n_masses, dtype=complex)
            force[-1] = z_seat  # unit seat displacement through K4, C4 (eq. 2d)
            x = np.linalg.solve(-w * w * mass[d] + 1j * w * damping[d] + stiffness[d], force)
            stht = x[0]
            seat_force = z_seat * (1.0 - x[-1])
            am = seat_force / (-w * w)
            dpmi = seat_force / (1j * w)
            del stht, am, dpmi
    return n * FREQ_HZ.size / (time.perf_counter() - start)


def metrics_throughput(n: int, rng: np.random.Generator, repeat: int) -> tuple[float, float]:
    """Designs/s of :func:`compute_metrics` (best of ``repeat``) and the CPU seconds of that run, all threads."""
    seeds = rng.integers(0, 2**32, size=(n + METRICS_BLOCK - 1) // METRICS_BLOCK)
    blocks = [(int(seed), min(METRICS_BLOCK, n - i * METRICS_BLOCK)) for i, seed in enumerate(seeds)]
    designs = [random_designs(size, np.random.default_rng(seed)) for seed, size in blocks[:1]]
    # compile outside the timing: the parallel kernels (one block) and the serial ones (blocks in threads)
    compute_metrics(*(a[:16] for a in designs[0]))
    compute_metrics(*(a[:64] for a in designs[0]), chunk_size=16)
    del designs

    def run():
        # Designs are drawn inside the timing too, block by block, so memory stays
        # that of one block whatever n; drawing costs a few per cent.
        for seed, size in blocks:
            compute_metrics(*random_designs(size, np.random.default_rng(seed)))

    best = best_of(repeat, run)
    return n / best.wall_s, best.cpu_s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=1_000_000, help="designs for the metrics run")
    parser.add_argument("--frf-designs", type=int, default=100_000, help="designs for the FRF run (x 400 frequencies)")
    parser.add_argument("--naive-designs", type=int, default=100, help="designs for the naive baseline")
    parser.add_argument("--repeat", type=int, default=3, help="timed runs per stage; the best is reported")
    parser.add_argument("--quick", action="store_true", help="small sizes, one run each: a smoke test")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    if args.quick:
        args.designs, args.frf_designs, args.naive_designs, args.repeat = 20_000, 5_000, 10, 1
    rng = np.random.default_rng(args.seed)
    print(f"backend: {resolve_backend('auto')}; frequencies: {FREQ_HZ.size} from {FREQ_HZ[0]} to {FREQ_HZ[-1]} Hz; "
          f"best of {args.repeat} run(s) per stage")

    m, k, c = random_designs(args.frf_designs, rng)
    rates = frf_throughput(m, k, c, args.repeat)
    frf_rate = rates["kernel", "all"]
    print(f"FRF: {args.frf_designs} designs x {FREQ_HZ.size} frequencies: {frf_rate:,.0f} points/s on all cores, "
          f"{rates['kernel', 'one']:,.0f} on one thread (STHT, AM and DPMI per point)")
    ratios = {}
    if ("c", "all") in rates:
        ratios = {threads: rates["kernel", threads] / rates["c", threads] for threads in ("all", "one")}
        print(f"C reference loop (C compiler {_c_reference.FLAGS_TEXT}, complex double, same designs, alternating runs): "
              f"{rates['c', 'all']:,.0f} points/s on all cores, {rates['c', 'one']:,.0f} on one thread; "
              f"kernel / C: {ratios['all']:.2f} on all cores, {ratios['one']:.2f} on one thread (goal >= 1.0)")
    naive_rate = naive_throughput(m[:args.naive_designs], k[:args.naive_designs], c[:args.naive_designs])
    print(f"naive baseline (numpy.linalg.solve per design and frequency, {args.naive_designs} designs): "
          f"{naive_rate:,.0f} points/s; speed-up {frf_rate / naive_rate:,.0f}x")
    del m, k, c

    metrics_rate, metrics_cpu_s = metrics_throughput(args.designs, rng, args.repeat)
    print(f"metrics: {args.designs} designs in {args.designs / metrics_rate:.2f} s ({metrics_cpu_s:.2f} s CPU over all "
          f"threads): {metrics_rate:,.0f} designs/s (64-point grid, 0.5-20 Hz, refined peaks, modal analysis)")
    rss = peak_rss_mib()
    print(f"peak RSS {rss:.0f} MiB")
    print(json.dumps({"frf_points_per_s": round(frf_rate), "naive_points_per_s": round(naive_rate),
                      "speedup": round(frf_rate / naive_rate, 1), "metrics_designs_per_s": round(metrics_rate),
                      "metrics_cpu_s": round(metrics_cpu_s, 2),
                      "frf_one_thread_points_per_s": round(rates["kernel", "one"]),
                      "c_points_per_s": round(rates.get(("c", "all"), float("nan"))) if ratios else None,
                      "ratio_to_c_all_cores": round(ratios["all"], 3) if ratios else None,
                      "ratio_to_c_one_thread": round(ratios["one"], 3) if ratios else None,
                      "peak_rss_mib": round(rss, 1)}))


if __name__ == "__main__":
    main()
