"""The paper's surgery on a sheet of cubes curled until its ends meet.

    python examples/patches/surgery.py [--nx 20] [--ny 2] [--epsilon 1e-3] [--explain]

Nothing folds here: the sheet is laid on a cylinder (vertex (i, j, k) at angle
2 pi i / nx, radius R - k a with R = nx a / (2 pi)), so that its x = nx end face lies
on its x = 0 one. The surgery patch then merges the facing boundary quads, and the
open sheet (Betti numbers 1 0 0 0) becomes a closed tube (1 1 0 0). Prints the
counts and Betti numbers before and after, and the matches rewritten.
"""

import argparse

import numpy as np
import topocoll as tc
from topocoll import rules as R


def curled_sheet(nx: int, ny: int, a: float = 1.0) -> tc.Complex:
    """sheet(nx, ny, a) with its vertices moved onto a cylinder (axis y)."""
    s = tc.sheet(nx, ny, a)
    i, j, k = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1), np.arange(2), indexing="ij")
    ids = ((i * (ny + 1) + j) * 2 + k).ravel()  # the sheet's vertex numbering
    radius = nx * a / (2 * np.pi)
    r = (radius - k * a).ravel()
    theta = (2 * np.pi * i / nx).ravel()
    s.field(0, "px")[ids] = r * np.sin(theta)
    s.field(0, "py")[ids] = (j * a).ravel()
    s.field(0, "pz")[ids] = radius - r * np.cos(theta)
    return s


def line(label: str, c: tc.Complex) -> str:
    return f"{label}: counts {' '.join(map(str, c.counts))} betti {' '.join(map(str, c.betti()))} valid {c.is_valid()}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nx", type=int, default=20)
    parser.add_argument("--ny", type=int, default=2)
    parser.add_argument("--epsilon", type=float, default=1e-3)
    parser.add_argument("--explain", action="store_true", help="print the compiled patch and its plan")
    args = parser.parse_args()
    s = curled_sheet(args.nx, args.ny)
    print(line("before", s))
    surgery = R.models.surgery(3, args.epsilon, corners=4).compile(s)
    if args.explain:
        print(surgery.explain(s))
    r = surgery.apply(s, 10, until_fixpoint=True)
    print(f"merged {r.applied[0]} pairs of faces; no match left after {r.steps} steps")
    print(line("after", s))


if __name__ == "__main__":
    main()
