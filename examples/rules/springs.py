"""The paper's mass-spring model written as transformations (init_0, init_1,
update_spring, integration), checked against the built-in paper_euler integrator.

    python examples/rules/springs.py [--steps 200]
"""

import argparse

import numpy as np
import topocoll as tc
from topocoll import rules as R


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200)
    args = parser.parse_args()
    s = tc.sheet(6, 2)
    R.models.declare_mechanics_records(s)
    R.models.init_vertices().apply(s)  # v => v + {m = 1.0, vx = 0.0, ...}
    R.models.init_edges().apply(s, parameters={"k": 10.0, "mu": 0.5})
    s.field(0, "pz")[:] += 0.1 * np.sin(np.arange(s.count(0)))  # a disturbance
    builtin = s.copy()

    loop = R.Loop(s).add(R.models.update_spring()).add(R.models.integration())
    loop.run(args.steps)

    m = tc.Mechanics(builtin, "paper_euler", 0.01, k=10.0, mu=0.5, diagonals=False, rest="L0")
    m.run(args.steps)
    worst = max(np.abs(s.field(0, f) - builtin.field(0, f)).max() for f in ("px", "py", "pz"))
    print(f"{args.steps} steps: largest position difference, transformations vs built-in: {worst:.2e}")


if __name__ == "__main__":
    main()
