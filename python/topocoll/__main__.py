"""``python -m topocoll sweep FILE.toml``: the Python side of the topocoll command (the
other subcommands are the C++ command's)."""

import sys

from .sweeps import main

if len(sys.argv) < 2 or sys.argv[1] != "sweep":
    print("usage: python -m topocoll sweep FILE.toml [--scheduler ADDRESS] [--workers N] [--out FILE]", file=sys.stderr)
    sys.exit(2)
try:
    sys.exit(main(sys.argv[2:]))
except KeyboardInterrupt:
    print("topocoll sweep: interrupted; the tasks left were cancelled", file=sys.stderr)
    sys.exit(130)
