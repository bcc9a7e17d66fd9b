"""A sweep of 64 runs of the 20x2 tube scene (k and mu over an 8x8 grid) on an embedded
Dask LocalCluster of 2 workers (one thread each), beside the same 64 runs made one after
the other in this process (topocoll.sweeps.run_one, one engine thread), in the same run.
Both tables are checked to agree run by run (closure step, final energy) first.

    .venv/bin/python bench/bench_sweep.py [--runs 64] [--workers 2] [--repeats 3]

Goal: the cluster >= 1.8x the serial runs (2 workers on the 2-core machine). The
cluster's start (about 2 s) is counted on its side.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import topocoll as tc
from topocoll import sweeps


def parameter_grid(runs: int) -> list[dict[str, float]]:
    side = int(round(runs**0.5))
    ks = np.linspace(6.0, 14.0, side).tolist()
    mus = np.linspace(1.0, 3.0, runs // side).tolist()
    return [{"nx": 20, "ny": 2, "k": k, "mu": mu, "settle_steps": 200} for k in ks for mu in mus]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=64)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    runs = parameter_grid(a.runs)
    serial, cluster = [], []
    for _ in range(a.repeats):
        t0 = time.perf_counter()
        rows = [sweeps.run_one("tube", i, p) for i, p in enumerate(runs)]
        serial.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        table = tc.sweep("tube", runs, workers=a.workers)
        cluster.append(time.perf_counter() - t0)
        for row, (_, got) in zip(rows, table.iterrows()):
            assert row["error"] == "" and got["error"] == "", (row["error"], got["error"])
            assert row["closure_step"] == got["closure_step"] and row["final_energy"] == got["final_energy"]
    s, c = statistics.median(serial), statistics.median(cluster)
    print(f"sweep of {len(runs)} runs of the 20x2 tube scene, medians of {a.repeats}")
    print(f"{'serial s':>10} {'cluster s':>10} {'workers':>8} {'speed-up':>9} {'per run ms':>11}")
    print(f"{s:10.2f} {c:10.2f} {a.workers:8d} {s / c:8.2f}x {1e3 * s / len(runs):11.1f}")
    print(f"goal: the cluster >= 1.8x the serial runs: {s / c:.2f}x, {'met' if s / c >= 1.8 else 'NOT met'}")


if __name__ == "__main__":
    main()
