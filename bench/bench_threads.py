"""The mechanics step on 1, 2 and 0 (= every core) threads, on an idle machine and with
one core kept busy by another program (a Python busy loop), on 2D grids of squares.

    .venv/bin/python bench/bench_threads.py [--sizes 127,1023] [--rounds 9]

Each configuration's step is timed in rounds that interleave the three thread counts,
so that a slow spell of this shared machine hits them alike; the figures are medians
over rounds and ratios to the 1-thread step measured in the same condition. The goal:
on a loaded machine threads=0 costs at most ~1.10x one thread. The positions after the
run are compared across thread counts: they must be bit-identical.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

import numpy as np
import topocoll as tc

THREADS = (1, 2, 0)
GOAL = 1.10


def mechanics(nx: int, threads: int) -> tuple[tc.Complex, tc.Mechanics]:
    c = tc.grid(nx, nx)
    m = tc.Mechanics(c, "symplectic_euler", 0.01, k=1.0, mu=0.1, rest=1.1, threads=threads)
    return c, m


def timed_rounds(nx: int, steps: int, rounds: int) -> tuple[dict[int, float], bool]:
    runs = {t: mechanics(nx, t) for t in THREADS}
    for _, m in runs.values():
        m.run(5)
    times: dict[int, list[float]] = {t: [] for t in THREADS}
    for _ in range(rounds):
        for t, (_, m) in runs.items():
            start = time.perf_counter()
            m.run(steps)
            times[t].append((time.perf_counter() - start) / steps)
    positions = [np.stack([c.field(0, f) for f in ("px", "py")]) for c, _ in runs.values()]
    identical = all(np.array_equal(positions[0], p) for p in positions[1:])
    return {t: statistics.median(v) for t, v in times.items()}, identical


def busy_core() -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", "while True: pass"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", default="127,1023")
    parser.add_argument("--rounds", type=int, default=9)
    args = parser.parse_args()
    print("symplectic_euler step on an n x n grid of squares (sides and diagonals as springs); medians over rounds\n")
    print(f"{'grid':>9} {'machine':>8} {'1 thr':>10} {'2 thr':>10} {'0 thr':>10} {'2t/1t':>6} {'0t/1t':>6} {'same':>5}")
    worst = 0.0
    for nx in (int(s) for s in args.sizes.split(",")):
        steps = max(1, 200 * 127 * 127 // (nx * nx))
        for loaded in (False, True):
            other = busy_core() if loaded else None
            try:
                time.sleep(0.3)  # let the busy loop start
                t, same = timed_rounds(nx, steps, args.rounds)
            finally:
                if other:
                    other.kill()
                    other.wait()
            if loaded:
                worst = max(worst, t[0] / t[1])
            print(
                f"{f'{nx}x{nx}':>9} {'loaded' if loaded else 'idle':>8}"
                + "".join(f" {1e3 * t[k]:8.3f}ms" for k in THREADS)
                + f" {t[2] / t[1]:6.2f} {t[0] / t[1]:6.2f} {'yes' if same else 'NO':>5}",
                flush=True,
            )
    print(f"\nGoal: threads=0 on a loaded machine <= {GOAL:.2f}x one thread; worst here {worst:.2f}x:", end=" ")
    print("met" if worst <= GOAL else "MISSED")


if __name__ == "__main__":
    main()
