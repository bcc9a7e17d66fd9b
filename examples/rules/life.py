"""Conway's Game of Life as a transformation: a neighborsfold counts the living
2-cells that share a vertex with each cell. A glider crosses a 24x24 grid.

    python examples/rules/life.py [--steps 40]
"""

import argparse

import numpy as np
import topocoll as tc
from topocoll import rules as R

c = R.var("c")
neighbours = R.neighborsfold(c, init={"n": 0}, step=lambda acc, item: {"n": acc.n + R.if_(item.alive, 1, 0)})
life = R.Transformation(
    "life",
    n=2,
    p=0,
    rules=[
        R.rule([c], [c + {"alive": (neighbours.n == 3) | (c.alive & (neighbours.n == 2))}]),
    ],
)


def show(alive: np.ndarray, n: int) -> str:
    board = alive.reshape(n, n).T[::-1]  # face (i, j) has id i n + j; y up
    return "\n".join("".join("#" if x else "." for x in row) for row in board)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=40)
    args = parser.parse_args()
    n = 24
    g = tc.grid(n, n)
    alive = g.add_field(2, "alive", "bool")
    for i, j in [(1, 0), (2, 1), (0, 2), (1, 2), (2, 2)]:
        alive[i * n + j + 3] = True
    compiled = life.compile(g)
    print(compiled.explain())
    start = np.flatnonzero(alive)
    compiled.apply(g, args.steps)
    print(show(alive, n))
    moved = np.flatnonzero(alive)
    print(f"after {args.steps} steps the glider moved by {(moved.min() - start.min()) // n} cells in x")


if __name__ == "__main__":
    main()
