"""The mass-spring step per spring: topocoll beside NVIDIA Warp's CPU backend, on the
grid size of Warp's own cloth benchmark (128 x 128 = 16,384 particles).

    .venv/bin/python bench/bench_warp.py [--dim 128] [--steps 200] [--repeats 7]

Warp: the cloth of Warp's benchmark (warp/examples/benchmarks/benchmark_cloth.py):
stretch springs along both axes, shear springs along both diagonals and bend
springs skipping one particle, stiffness 1000, damping 10, mass 0.1, two corners
fixed, gravity; one step is Warp's two kernels, the spring forces (atomic adds into
the particles' forces) and a semi-implicit Euler update, float32, written here after
that benchmark's. topocoll: the (dim - 1) x (dim - 1) grid of squares (the same
16,384 vertices; its springs are the sides and the diagonals, no bend springs),
symplectic Euler, float32 and float64, on 1 and 2 threads. Figures: ns per spring
per step, medians over repeats; the goal is topocoll faster per spring.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
import topocoll as tc
import warp as wp


@wp.kernel
def spring_forces(
    x: wp.array(dtype=wp.vec3),
    v: wp.array(dtype=wp.vec3),
    ends: wp.array(dtype=int),
    rest: wp.array(dtype=float),
    stiffness: wp.array(dtype=float),
    damping: wp.array(dtype=float),
    f: wp.array(dtype=wp.vec3),
):
    s = wp.tid()
    i = ends[2 * s]
    j = ends[2 * s + 1]
    d = x[i] - x[j]
    length = wp.length(d)
    e = d / length
    pull = e * (stiffness[s] * (length - rest[s]) + damping[s] * wp.dot(e, v[i] - v[j]))
    wp.atomic_sub(f, i, pull)
    wp.atomic_add(f, j, pull)


@wp.kernel
def semi_implicit_euler(
    x: wp.array(dtype=wp.vec3),
    v: wp.array(dtype=wp.vec3),
    f: wp.array(dtype=wp.vec3),
    inverse_mass: wp.array(dtype=float),
    dt: float,
):
    p = wp.tid()
    w = inverse_mass[p]
    gravity = wp.vec3()
    if w > 0.0:
        gravity = wp.vec3(0.0, -9.81, 0.0)
    v1 = v[p] + (f[p] * w + gravity) * dt
    x[p] = x[p] + v1 * dt
    v[p] = v1
    f[p] = wp.vec3()


def cloth(dim: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Particles, spring ends and inverse masses of Warp's benchmark cloth."""
    h = 0.1
    gx, gy = np.meshgrid(np.arange(dim), np.arange(dim))
    points = np.stack([gx.ravel() * h, np.zeros(dim * dim), gy.ravel() * h], axis=1).astype(np.float32)
    index = np.arange(dim * dim).reshape(dim, dim)  # index[y, x]
    pairs = [
        (index[:, 1:], index[:, :-1]),  # stretch along x
        (index[:, 2:], index[:, :-2]),  # bend along x
        (index[1:, :-1], index[:-1, 1:]),  # shear
        (index[1:, 1:], index[:-1, :-1]),  # shear
        (index[1:, :], index[:-1, :]),  # stretch along y
        (index[2:, :], index[:-2, :]),  # bend along y
    ]
    ends = np.concatenate([np.stack([a.ravel(), b.ravel()], axis=1) for a, b in pairs]).astype(np.int32)
    inverse_mass = np.full(dim * dim, 1 / 0.1, dtype=np.float32)
    inverse_mass[[index[0, 0], index[0, dim - 1]]] = 0.0
    return points, ends, inverse_mass


def warp_stepper(dim: int) -> tuple[Callable[[], None], int]:
    """Warp's cloth step on the CPU, compiled, and its number of springs."""
    points, ends, inverse_mass = cloth(dim)
    springs = len(ends)
    rest = np.linalg.norm(points[ends[:, 0]] - points[ends[:, 1]], axis=1).astype(np.float32)
    device = "cpu"
    x = wp.array(points, dtype=wp.vec3, device=device)
    v = wp.zeros(len(points), dtype=wp.vec3, device=device)
    f = wp.zeros(len(points), dtype=wp.vec3, device=device)
    e = wp.array(ends.ravel(), dtype=int, device=device)
    r = wp.array(rest, dtype=float, device=device)
    k = wp.array(np.full(springs, 1000.0, dtype=np.float32), dtype=float, device=device)
    c = wp.array(np.full(springs, 10.0, dtype=np.float32), dtype=float, device=device)
    w = wp.array(inverse_mass, dtype=float, device=device)
    dt = 1.0 / 60.0 / 16.0

    def steps(count: int) -> None:
        for _ in range(count):
            wp.launch(spring_forces, dim=springs, inputs=[x, v, e, r, k, c, f], device=device)
            wp.launch(semi_implicit_euler, dim=len(points), inputs=[x, v, f, w, dt], device=device)
        wp.synchronize()
        assert np.isfinite(x.numpy()).all()

    steps(1)  # compiles the kernels
    return steps, springs


def topocoll_stepper(dim: int, precision: str, threads: int) -> tuple[Callable[[int], None], int]:
    c = tc.grid(dim - 1, dim - 1, 0.1)
    m = tc.Mechanics(
        c,
        "symplectic_euler",
        1.0 / 60.0 / 16.0,
        k=1000.0,
        mu=10.0,
        rest=0.1,
        mass=0.1,
        precision=precision,
        threads=threads,
    )
    m.run(5)
    return (lambda count: m.run(count)), m.springs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dim", type=int, default=128)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args()
    wp.config.quiet = True
    wp.init()
    engines = {f"Warp {wp.__version__} CPU, float32": warp_stepper(args.dim)}
    for precision in ("float32", "float64"):
        for threads in (1, 2):
            label = f"topocoll {precision}, {threads} thread{'s' if threads > 1 else ''}"
            engines[label] = topocoll_stepper(args.dim, precision, threads)
    times: dict[str, list[float]] = {name: [] for name in engines}
    for _ in range(args.repeats):  # rounds interleave the engines
        for name, (steps, _) in engines.items():
            start = time.perf_counter()
            steps(args.steps)
            times[name].append((time.perf_counter() - start) / args.steps)
    print(f"{args.dim} x {args.dim} particles; ns per spring per step, medians of {args.repeats} rounds")
    print(f"of {args.steps} steps each, the engines interleaved\n")
    print(f"{'engine':<34} {'springs':>8} {'us/step':>9} {'ns/spring':>10} {'vs Warp':>8}")
    ns = {name: 1e9 * statistics.median(times[name]) / engines[name][1] for name in engines}
    warp_ns = next(iter(ns.values()))
    for name, (_, springs) in engines.items():
        print(
            f"{name:<34} {springs:>8} {1e6 * statistics.median(times[name]):9.1f} {ns[name]:10.2f}"
            f" {warp_ns / ns[name]:8.2f}"
        )
    best = min(v for name, v in ns.items() if name.endswith("1 thread"))
    print(
        "\nGoal: topocoll faster per spring than Warp's CPU backend (one thread each, topocoll's faster precision):"
        f" {'met' if best < warp_ns else 'MISSED'} ({warp_ns / best:.2f}x)"
    )


if __name__ == "__main__":
    main()
