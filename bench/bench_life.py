"""Game of Life on an n x n grid: topocoll's Life transformation (a neighborsfold
over the 0-neighbourhood, compiled) on 1 and 2 threads, beside a NumPy step
(shifted slices of the padded board) and the same step in NumPy on the complex's
adjacency (a CSR gather and reduceat: what
any complex, not only a grid, allows), and a NetworkX step (the same neighbourhood
as a graph), measured in the same run. All are checked to agree first.

    .venv/bin/python bench/bench_life.py [--n 1000] [--networkx-n 200] [--repeats 5]

NetworkX is run on a smaller grid (it needs minutes and gigabytes for 10^6 cells);
rates are cell updates per second, which do not depend on the size for it.
"""

from __future__ import annotations

import argparse
import statistics
import time

import networkx as nx
import numpy as np
import topocoll as tc


def board(n: int) -> tc.Complex:
    g = tc.grid(n, n)
    alive = g.add_field(2, "alive", "bool")
    ids = np.arange(n * n, dtype=np.uint64)
    alive[:] = ((ids * np.uint64(2654435761)) >> np.uint64(7)) % np.uint64(3) == 0
    return g


def numpy_step(alive: np.ndarray) -> np.ndarray:
    """Face (i, j) has id i n + j: the board is alive.reshape(n, n), no wrap-around."""
    n = alive.shape[0]
    padded = np.zeros((n + 2, n + 2), dtype=np.uint8)
    padded[1:-1, 1:-1] = alive
    count = sum(padded[1 + di : n + 1 + di, 1 + dj : n + 1 + dj] for di in (-1, 0, 1) for dj in (-1, 0, 1) if di or dj)
    return (count == 3) | (alive & (count == 2))


def numpy_csr_step(alive: np.ndarray, offsets: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """The same step on the complex's adjacency (any complex, not only grids)."""
    gathered = alive[indices].astype(np.int64)
    count = np.add.reduceat(gathered, offsets[:-1]) if len(indices) else np.zeros(len(alive), np.int64)
    count[offsets[:-1] == offsets[1:]] = 0
    return (count == 3) | (alive & (count == 2))


def networkx_graph(g: tc.Complex) -> nx.Graph:
    offsets, indices = g.csr("neighbors", 2, 0)
    graph = nx.Graph()
    graph.add_nodes_from(range(g.count(2)))
    for f in range(g.count(2)):
        graph.add_edges_from((f, int(h)) for h in indices[offsets[f] : offsets[f + 1]] if h > f)
    return graph


def networkx_step(graph: nx.Graph, alive: dict) -> dict:
    out = {}
    for node in graph:
        count = sum(1 for other in graph[node] if alive[other])
        out[node] = count == 3 or (alive[node] and count == 2)
    return out


def median_time(f, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1000)
    parser.add_argument("--networkx-n", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--steps", type=int, default=10, help="steps per timed topocoll run")
    args = parser.parse_args()

    # Agreement on a small board: topocoll, NumPy and NetworkX, 5 steps.
    small = board(40)
    life = tc.rules.models.game_of_life().compile(small)
    reference = small.field(2, "alive").copy().reshape(40, 40)
    graph = networkx_graph(small)
    state = dict(enumerate(small.field(2, "alive").tolist()))
    for _ in range(5):
        life.apply(small)
        reference = numpy_step(reference)
        state = networkx_step(graph, state)
    assert np.array_equal(small.field(2, "alive").reshape(40, 40), reference), "topocoll and NumPy disagree"
    assert np.array_equal(reference.ravel(), np.array([state[k] for k in range(1600)])), "NetworkX disagrees"
    flat = board(40).field(2, "alive").copy()
    offsets, indices = small.csr("neighbors", 2, 0)
    for _ in range(5):
        flat = numpy_csr_step(flat, offsets, indices)
    assert np.array_equal(flat, reference.ravel()), "NumPy on the adjacency disagrees"

    n = args.n
    cells = n * n
    g = board(n)
    life = tc.rules.models.game_of_life().compile(g)
    rows = []
    for threads in (1, 2):
        life.apply(g, threads=threads)  # views built once, outside the timing
        t = median_time(lambda threads=threads: life.apply(g, args.steps, threads=threads), args.repeats) / args.steps
        rows.append((f"topocoll, {threads} thread{'s' if threads > 1 else ''}", n, t, cells / t))
    alive = g.field(2, "alive").reshape(n, n).copy()
    t_numpy = median_time(lambda: numpy_step(alive), args.repeats)
    rows.append(("NumPy, board slices", n, t_numpy, cells / t_numpy))
    offsets, indices = g.csr("neighbors", 2, 0)
    flat = g.field(2, "alive").copy()
    t_csr = median_time(lambda: numpy_csr_step(flat, offsets, indices), args.repeats)
    rows.append(("NumPy, adjacency (CSR)", n, t_csr, cells / t_csr))
    m = args.networkx_n
    small = board(m)
    graph = networkx_graph(small)
    state = dict(enumerate(small.field(2, "alive").tolist()))
    t_nx = median_time(lambda: networkx_step(graph, state), max(1, args.repeats // 2))
    rows.append((f"NetworkX ({m}x{m})", m, t_nx, m * m / t_nx))

    print(f"== Game of Life, {n}x{n} grid, median of {args.repeats}")
    print(f"{'':28} {'grid':>6} {'ms/step':>10} {'cell-updates/s':>16}")
    for name, size, t, rate in rows:
        print(f"{name:28} {size:>6} {t * 1e3:>10.2f} {rate:>16.3g}")
    one, two, numpy_rate, csr_rate, nx_rate = (r[3] for r in rows)
    print(
        f"2 threads vs NumPy: {two / numpy_rate:.2f}x on board slices, {two / csr_rate:.2f}x on the adjacency "
        f"(goal >= 1x); vs NetworkX: {two / nx_rate:.0f}x "
        f"(goal >= 100x); 1 -> 2 threads: {two / one:.2f}x (goal >= 1.7x); "
        f"2 threads: {two:.3g} cell-updates/s (goal >= 1e8)"
    )


if __name__ == "__main__":
    main()
