"""``python -m topocoll sweep FILE.toml`` and ``python -m topocoll pictures``: the
Python side of the topocoll command (the other subcommands are the C++ command's)."""

import sys

usage = (
    "usage: python -m topocoll sweep FILE.toml [--scheduler ADDRESS] [--workers N] [--out FILE]\n"
    "       python -m topocoll pictures [--out DIR] [--size WxH] [--fps N]\n"
    "       python -m topocoll movie RUN.xdmf --out run.mp4 [--color-by FIELD] [--size WxH] [--fps N]"
)
command = sys.argv[1] if len(sys.argv) > 1 else ""
if command == "pictures":
    from .pictures import main as pictures

    sys.exit(pictures(sys.argv[2:]))
if command == "movie":
    from .pictures import movie_main

    try:
        sys.exit(movie_main(sys.argv[2:]))
    except (OSError, ValueError, RuntimeError) as e:
        print(f"topocoll movie: error: {e}", file=sys.stderr)
        sys.exit(1)
if command != "sweep":
    print(usage, file=sys.stderr)
    sys.exit(2)

from .sweeps import main  # noqa: E402

try:
    sys.exit(main(sys.argv[2:]))
except KeyboardInterrupt:
    print("topocoll sweep: interrupted; the tasks left were cancelled", file=sys.stderr)
    sys.exit(130)
