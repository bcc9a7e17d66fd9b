"""A sweep of 64 runs of the 20x2 tube scene (k and mu over an 8x8 grid) on an embedded
Dask LocalCluster of 2 workers (one thread each), beside the same 64 runs made one after
the other in this process (topocoll.sweeps.run_one, one engine thread), in the same run.
Both tables are checked to agree run by run (closure step, final energy) first.

    .venv/bin/python bench/bench_sweep.py [--runs 64] [--workers 2] [--repeats 3]

Goal: the cluster >= 1.8x the serial runs (2 workers on the 2-core machine). Two
cluster figures: the embedded one (`client=None`: the cluster's start and the workers'
first import of topocoll counted), and a cluster already running (`client=` a Client of
a LocalCluster that ran one sweep before).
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
    from distributed import Client, LocalCluster

    def check(rows: list[dict[str, object]], table: object) -> None:
        for row, (_, got) in zip(rows, table.iterrows()):  # type: ignore[attr-defined]
            assert row["error"] == "" and got["error"] == "", (row["error"], got["error"])
            assert row["closure_step"] == got["closure_step"] and row["final_energy"] == got["final_energy"]

    serial, embedded, running = [], [], []
    with (
        LocalCluster(n_workers=a.workers, threads_per_worker=1, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        tc.sweep("tube", runs[: 2 * a.workers], client=client)  # the workers import topocoll
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            rows = [sweeps.run_one("tube", i, p) for i, p in enumerate(runs)]
            serial.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            check(rows, tc.sweep("tube", runs, client=client))
            running.append(time.perf_counter() - t0)
    for _ in range(a.repeats):
        t0 = time.perf_counter()
        check(rows, tc.sweep("tube", runs, workers=a.workers))
        embedded.append(time.perf_counter() - t0)
    s, r, e = statistics.median(serial), statistics.median(running), statistics.median(embedded)
    print(f"sweep of {len(runs)} runs of the 20x2 tube scene, {a.workers} workers, medians of {a.repeats}")
    print(f"{'serial s':>10} {'running s':>10} {'speed-up':>9} {'embedded s':>11} {'speed-up':>9} {'per run ms':>11}")
    print(f"{s:10.2f} {r:10.2f} {s / r:8.2f}x {e:11.2f} {s / e:8.2f}x {1e3 * s / len(runs):11.1f}")
    for what, t in (("a running cluster", r), ("the embedded cluster, its start counted", e)):
        print(f"goal: >= 1.8x the serial runs, on {what}: {s / t:.2f}x, {'met' if s / t >= 1.8 else 'NOT met'}")


if __name__ == "__main__":
    main()
