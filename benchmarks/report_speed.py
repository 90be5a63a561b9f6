"""The report stage: its two-stage bootstrap against a plain loop, and the whole stage's time.

The report's intervals come from ``bootstrap_sums``: every resample's per-column sums as one
weight-matrix product per chunk of resamples. The reference, in the same run, draws the very
same resamples (``two_stage_draws``, same seed) and sums them one resample at a time with
index arrays, the obviously right way. Both must give the same sums (the script fails
otherwise). Then the whole report of ``--results`` (``write_report``: table, intervals,
figures, the example replay) is timed once. Prints one JSON line: the bootstrap's seconds,
the reference's, their ratio, and the report's seconds.

    python benchmarks/report_speed.py --results runs/paper/results
    python benchmarks/report_speed.py --results runs/paper/results --resamples 2000
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time

import numpy as np

from antplan.experiments.evaluate import load_rows
from antplan.experiments.report import (
    BOOT_CHUNK,
    BOOT_SEED,
    QUANTITIES,
    bootstrap_sums,
    sequences,
    two_stage_draws,
    write_report,
)


def columns(results: str) -> tuple[list[int], np.ndarray]:
    """Group sizes (sequences per environment) and one column per (policy, quantity), as the
    report resamples them, of the policies that ran on every environment (not the oracles on
    their first K)."""
    seqs = sequences(load_rows(results))
    keys = sorted(set.union(*(set(d) for d in seqs.values())))
    seqs = {p: d for p, d in seqs.items() if len(d) == len(keys)}
    cols = []
    for d in seqs.values():
        for q in QUANTITIES:
            if q == "cost":
                cols.append([d[k][0].sum() for k in keys])
            elif q == "tasks":
                cols.append([len(d[k][0]) for k in keys])
            elif q == "prep":
                cols.append([d[k][1] for k in keys])
            else:
                cols.append([d[k][0][len(d[k][0]) // 2 :].sum() for k in keys])
    envs = [k[0] for k in keys]
    return [envs.count(e) for e in sorted(set(envs))], np.array(cols, dtype=np.float64).T


def reference_sums(sizes: list[int], cols: np.ndarray, n_boot: int) -> np.ndarray:
    """The same resamples as ``bootstrap_sums``, summed one at a time."""
    sizes_a = np.asarray(sizes, dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(sizes_a)[:-1]])
    rng = np.random.default_rng(BOOT_SEED)
    out = np.empty((n_boot, cols.shape[1]))
    for start in range(0, n_boot, BOOT_CHUNK):
        n = min(BOOT_CHUNK, n_boot - start)
        groups, units = two_stage_draws(sizes_a, n, rng)
        for b in range(n):
            rows = [offsets[g] + units[b, j, : sizes_a[g]] for j, g in enumerate(groups[b])]
            out[start + b] = cols[np.concatenate(rows)].sum(axis=0)
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--results", required=True, help="an 'antplan evaluate' results folder")
    p.add_argument("--resamples", type=int, default=10_000, help="bootstrap resamples")
    args = p.parse_args()
    sizes, cols = columns(args.results)
    t = time.process_time()
    fast = bootstrap_sums(sizes, cols, args.resamples)
    t_fast = time.process_time() - t
    t = time.process_time()
    slow = reference_sums(sizes, cols, args.resamples)
    t_ref = time.process_time() - t
    if not np.allclose(fast, slow, rtol=1e-12, atol=1e-6):
        print("report_speed: the bootstrap differs from the reference", file=sys.stderr)
        return 1
    with tempfile.TemporaryDirectory() as out:
        t = time.perf_counter()
        write_report(args.results, out)
        t_report = time.perf_counter() - t
    print(json.dumps({
        "environments": len(sizes), "sequences": int(sum(sizes)), "columns": cols.shape[1],
        "resamples": args.resamples, "bootstrap_s": round(t_fast, 3),
        "reference_s": round(t_ref, 3), "ratio": round(t_ref / t_fast, 1),
        "report_s": round(t_report, 2),
    }))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
