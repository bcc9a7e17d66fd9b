"""Draw the work-precision plot from bench_work_precision's CSV: wall time per
simulated time unit against the error at t = 60, log-log, one line per integrator and precision
(float32 dashed).

    python bench/plot_work_precision.py work_precision.csv work_precision.png
"""

import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(src: str, dst: str) -> None:
    curves = defaultdict(list)
    with open(src) as f:
        for row in csv.DictReader(f):
            label = row["integrator"] + (" float32" if row.get("precision") == "float32" else "")
            curves[label].append((float(row["error"]), float(row["seconds_per_time_unit"])))
    fig, ax = plt.subplots(figsize=(7, 5), dpi=120)
    for name, points in curves.items():
        points.sort(key=lambda point: point[1])  # by cost: a float32 floor folds back
        style = "x--" if name.endswith("float32") else "o-"
        ax.loglog([e for e, _ in points], [t for _, t in points], style, label=name, markersize=4)
    ax.axvline(1e-4, color="grey", linestyle=":", linewidth=1)
    ax.set_xlabel("error at t = 60 (largest vertex distance to rk4 at dt = 1e-4)")
    ax.set_ylabel("wall time per simulated time unit (s)")
    ax.set_title("20x2 fold: work against precision (one thread)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(dst)
    print(f"wrote {dst}")


if __name__ == "__main__":
    main(
        sys.argv[1] if len(sys.argv) > 1 else "work_precision.csv",
        sys.argv[2] if len(sys.argv) > 2 else "work_precision.png",
    )
