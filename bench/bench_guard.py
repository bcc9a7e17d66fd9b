"""What the kernels' NaN/Inf check costs: the explicit mechanics step on the n x n
fold sheet, by bench_guard (the library's checked kernels) and bench_guard_unchecked
(the same sources without the check), run in turn, each process timing its own
rounds. Prints the medians over the processes and the cost of the check.

    python bench/bench_guard.py [--size 1000] [--processes 3] [--steps 20] [--threads 1] [--build build/cpp]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from collections import defaultdict
from pathlib import Path
from statistics import median


def run(program: Path, args: argparse.Namespace) -> dict[str, float]:
    out = subprocess.run(
        [str(program), "--size", str(args.size), "--steps", str(args.steps), "--threads", str(args.threads)],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return {line.split("\t")[1]: float(line.split("\t")[3]) for line in out.splitlines() if "\t" in line}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--size", type=int, default=1000)
    p.add_argument("--processes", type=int, default=3, help="runs of each program, interleaved")
    p.add_argument("--steps", type=int, default=20)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--build", default="build/cpp")
    args = p.parse_args()
    bench = Path(args.build) / "bench"
    times: dict[tuple[str, str], list[float]] = defaultdict(list)
    for _ in range(args.processes):
        for variant in ("bench_guard", "bench_guard_unchecked"):
            for integrator, seconds in run(bench / variant, args).items():
                times[variant, integrator].append(seconds)
    print(f"explicit step on the {args.size}x{args.size} fold sheet, {args.threads} thread(s); "
          f"medians of {args.processes} processes x 5 rounds")  # fmt: skip
    print(f"{'integrator':>17} {'checked ms':>11} {'unchecked ms':>13} {'check cost':>11}")
    worst = -1e9
    for integrator in sorted({k[1] for k in times}):
        checked = median(times["bench_guard", integrator]) * 1e3
        unchecked = median(times["bench_guard_unchecked", integrator]) * 1e3
        cost = checked / unchecked - 1
        worst = max(worst, cost)
        print(f"{integrator:>17} {checked:11.2f} {unchecked:13.2f} {100 * cost:10.1f}%")
    print(f"goal: the check costs <= 2% of the step (worst here: {100 * worst:.1f}%)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
