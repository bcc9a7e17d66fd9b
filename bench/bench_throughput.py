"""Throughput of one mechanics step on sheets of cubes, on 1 and 2 threads, beside a
NumPy implementation of the same step and the memory-bandwidth roofline of the step
(from a STREAM-like triad measured in the same run).

    .venv/bin/python bench/bench_throughput.py [--sizes 20,100,316,1000] [--schemes ...]

Bytes counted per step (the traffic topocoll's kernels must move, each array read
or written once; gathers of neighbour positions are assumed to hit cache):
  one force evaluation: 152 B per vertex (offsets 32, p and v 48, the owned sums
  written, read and completed 72) + 64 B per spring (other end 4, rest length 8,
  its force written 24 and read back 24, the incoming id 4);
  the updates per vertex: paper_euler 168 B (p, v, a read and written, forces read),
  euler and symplectic_euler 120 B, verlet 240 B (two passes), rk4 1152 B (four
  stages of stage state, accumulators and forces).
implicit_euler's matrix-free solve has no such simple count and no NumPy twin here.
float32 rows (precision="float32", explicit schemes): the state, forces and sums are
4-byte values: 92 B per vertex (offsets 32, p and v 24, sums 36) + 40 B per spring
(other end 4, rest length 8 (stored in double), force 12 + 12, incoming id 4), and
half the update bytes.
"""

from __future__ import annotations

import argparse
import gc
import statistics
import subprocess
import time

import numpy as np
import topocoll as tc

FORCE_BYTES = {"float64": (152, 64), "float32": (92, 40)}  # per vertex, per spring
UPDATE_BYTES = {"paper_euler": 168, "euler": 120, "symplectic_euler": 120, "verlet": 240, "rk4": 1152}
FORCES_PER_STEP = {"paper_euler": 1, "euler": 1, "symplectic_euler": 1, "verlet": 1, "rk4": 4}


class NumpyStep:
    """The same mass-spring step in NumPy: gathers, vector arithmetic, bincount sums."""

    def __init__(self, complex: tc.Complex, springs: dict, scheme: str, dt: float, frac: float):
        self.n = complex.count(0)
        self.p = np.stack([complex.field(0, c).copy() for c in ("px", "py", "pz")])
        self.v = np.stack([complex.field(0, c).copy() for c in ("vx", "vy", "vz")])
        self.a_prev = np.zeros_like(self.p)
        self.a, self.b = springs["a"], springs["b"]
        self.L0 = springs["rest_start"] + frac * (springs["rest_end"] - springs["rest_start"])
        self.k, self.mu = springs["k"], springs["mu"]
        self.scheme, self.dt = scheme, dt

    def accelerations(self, p: np.ndarray, v: np.ndarray) -> np.ndarray:
        d = p[:, self.b] - p[:, self.a]
        L = np.sqrt((d * d).sum(axis=0))
        e = d / L
        dL = ((v[:, self.b] - v[:, self.a]) * e).sum(axis=0)
        f = self.k * (self.L0 - L) - self.mu * dL
        fe = f * e  # the force on b; on a it is the opposite
        out = np.empty_like(p)
        for c in range(p.shape[0]):
            out[c] = np.bincount(self.b, weights=fe[c], minlength=self.n) - np.bincount(
                self.a, weights=fe[c], minlength=self.n
            )
        return out  # unit masses

    def step(self) -> None:
        dt, p, v = self.dt, self.p, self.v
        if self.scheme == "rk4":
            a1 = self.accelerations(p, v)
            p2, v2 = p + 0.5 * dt * v, v + 0.5 * dt * a1
            a2 = self.accelerations(p2, v2)
            p3, v3 = p + 0.5 * dt * v2, v + 0.5 * dt * a2
            a3 = self.accelerations(p3, v3)
            p4, v4 = p + dt * v3, v + dt * a3
            a4 = self.accelerations(p4, v4)
            self.p = p + dt / 6 * (v + 2 * v2 + 2 * v3 + v4)
            self.v = v + dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
            return
        a = self.accelerations(p, v)
        if self.scheme == "paper_euler":
            self.v, self.p, self.a_prev = v + dt * self.a_prev, p + dt * v, a
        elif self.scheme == "euler":
            self.p, self.v = p + dt * v, v + dt * a
        else:  # symplectic_euler; verlet costs one evaluation too
            self.v = v + dt * a
            self.p = p + dt * self.v


def median_step_seconds(step, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        step()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def triad_bandwidth(program: str, threads: int) -> float:
    """The STREAM-like triad's bytes/s, measured by the C++ bench_triad in this run."""
    out = subprocess.run([program, "40000000", str(threads)], check=True, capture_output=True, text=True)
    return float(out.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", default="20,100,316,1000")
    parser.add_argument("--triad", default="build/cpp/bench/bench_triad", help="the bench_triad program (make bench)")
    parser.add_argument("--schemes", default="paper_euler,euler,symplectic_euler,verlet,rk4,implicit_euler")
    parser.add_argument("--precisions", default="float64,float32", help="float32 runs the explicit schemes only")
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    schemes = args.schemes.split(",")
    precisions = args.precisions.split(",")
    bandwidth = {t: triad_bandwidth(args.triad, t) for t in (1, 2)}
    print(
        f"STREAM-like triad in this run: {bandwidth[1] / 1e9:.1f} GB/s on 1 thread, {bandwidth[2] / 1e9:.1f} GB/s on 2"
    )
    print("Step times are medians; the fold scene at t = 10 (inside the ramp).\n")
    header = (
        f"{'sheet':>9} {'scheme':>17} {'prec':>7} {'thr':>3} {'us/step':>11} {'Mspring/s':>10} {'roofline':>8}"
        f" {'NumPy us':>11} {'x NumPy':>8} {'2t/1t':>6}"
    )
    print(header)
    summary = {}
    for n in sizes:
        ny = 2 if n == 20 else n
        scene = tc.FoldScene(nx=n, ny=ny)
        scene.run(1000 if n <= 100 else 3)  # leave the flat start
        c = scene.complex
        vertices, repeats = c.count(0), (5 if n == 20 else 7 if n <= 100 else 5 if n <= 316 else 3)
        for scheme, precision in [(s, p) for s in schemes for p in precisions]:
            if precision == "float32" and scheme not in UPDATE_BYTES:
                continue
            per_thread = {}
            numpy_us = None
            for threads in (1, 2):
                m = tc.Mechanics(
                    c,
                    scheme,
                    0.01,
                    k=10.0,
                    mu=2.0,
                    rest=1.0,
                    rest_end="L0_target",
                    ramp_time=50.0,
                    threads=threads,
                    precision=precision,
                    cg_max_iterations=1000,
                )
                springs = m.springs
                # Steps are timed in runs: a call costs about a microsecond from Python, and a
                # float32 state is copied from and back to the fields once per call.
                batch = 100 if n == 20 else 5 if n <= 316 else 3
                m.run(1)
                seconds = median_step_seconds(lambda m=m, batch=batch: m.run(batch), repeats) / batch
                per_thread[threads] = seconds
                if threads == 1 and scheme in UPDATE_BYTES and precision == "float64":
                    ns = NumpyStep(c, m.spring_arrays(), scheme, 0.01, 10.0 / 50.0)
                    ns.step()
                    numpy_us = 1e6 * median_step_seconds(ns.step, max(1, min(repeats, 5)))
                del m
                gc.collect()
            for threads in (1, 2):
                seconds = per_thread[threads]
                if scheme in UPDATE_BYTES:
                    per_vertex, per_spring = FORCE_BYTES[precision]
                    update = UPDATE_BYTES[scheme] // (2 if precision == "float32" else 1)
                    step_bytes = (
                        FORCES_PER_STEP[scheme] * (per_vertex * vertices + per_spring * springs) + update * vertices
                    )
                    roofline = f"{step_bytes / bandwidth[threads] / seconds:7.0%}"
                else:
                    roofline = "   -"
                versus = f"{numpy_us / (1e6 * seconds):8.1f}" if numpy_us and threads == 2 else ""
                speedup = f"{per_thread[1] / per_thread[2]:6.2f}" if threads == 2 else ""
                nump = f"{numpy_us:11.0f}" if numpy_us and threads == 1 else ""
                print(
                    f"{f'{n}x{ny}':>9} {scheme:>17} {precision:>7} {threads:>3} {1e6 * seconds:11.1f}"
                    f" {springs / seconds / 1e6:10.1f} {roofline:>8} {nump:>11} {versus:>8} {speedup:>6}"
                )
                summary[(n, scheme, precision, threads)] = (seconds, roofline)
        del scene, c
        gc.collect()
    if 1000 in sizes:
        print("\nGoals on the 1000x1000 sheet (explicit step, symplectic_euler): >= 50% of the roofline, >= 30x NumPy,")
        print(">= 1.7x from 1 to 2 threads. See the rows above.")
    for n in sizes:
        for threads in (1, 2):
            double, single = (summary.get((n, "symplectic_euler", p, threads)) for p in ("float64", "float32"))
            if double and single:
                ratio = double[0] / single[0]
                print(
                    f"{n}x{2 if n == 20 else n} symplectic_euler on {threads} thread(s): float32 {ratio:.2f}x float64"
                    + (f" (goal >= 1.8x at 1000x1000: {'met' if ratio >= 1.8 else 'MISSED'})" if n == 1000 else "")
                )


if __name__ == "__main__":
    main()
