"""The paper's token transformation on the 20x2 sheet and on the closed tube.

    python examples/rules/moving_token.py [--steps 60]

On the open sheet the token runs to one end, turns and comes back; on the ring it
keeps going round. Prints the token's column every step.
"""

import argparse

import numpy as np
import topocoll as tc
from topocoll import rules as R

token = R.Transformation(
    "token",
    n=3,
    p=2,
    rules=[
        R.rule(["'back", "'token", "'cell"], ["'cell", "'back", "'token"], name="forward"),
        R.rule(["'back", "'token"], ["'token", "'back"], name="turn"),
    ],
)


def lay_track(s: tc.Complex, back: int, ahead: int) -> None:
    """Row j = 0 of the volumes is the track ('cell), row 1 a 'wall beside it."""
    value = s.add_field(3, "value", "symbol")
    value[:] = np.where(np.arange(s.count(3)) % 2 == 0, s.symbol("cell"), s.symbol("wall"))
    value[2 * back] = s.symbol("back")
    value[2 * ahead] = s.symbol("token")


def column(s: tc.Complex) -> int:
    return int(np.flatnonzero(s.field(3, "value") == s.symbol("token"))[0]) // 2


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=60)
    args = parser.parse_args()
    sheet, tube = tc.sheet(20, 2), tc.closed_ring_of_cubes(20, 2)
    lay_track(sheet, 0, 1)
    lay_track(tube, 19, 0)
    on_sheet, on_tube = token.compile(sheet), token.compile(tube)
    print(on_sheet.explain())
    path_sheet, path_tube = [], []
    for _ in range(args.steps):
        on_sheet.apply(sheet)
        on_tube.apply(tube)
        path_sheet.append(column(sheet))
        path_tube.append(column(tube))
    print("sheet:", " ".join(map(str, path_sheet)))
    print("tube: ", " ".join(map(str, path_tube)))


if __name__ == "__main__":
    main()
