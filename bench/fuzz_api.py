"""Fuzzes the Python API with atheris: the operations of the property-based tests
(tests/python/api_ops.py) driven by fuzzer bytes.

Each input builds a complex (the bytes choose the builder and its arguments), then
runs up to 24 random calls on it, checking after each the invariants of the tests:
every call returns or raises a documented exception, the complex is valid, a failed
call changes nothing, results do not depend on the thread count, a save loads back
exactly. A crash (a signal in the extension) or an exception that escapes is a
finding: libFuzzer stops and writes the input as ``crash-<sha1>``.

Coverage: atheris instruments the Python code it imports after ``instrument_imports``
(topocoll's package and api_ops), so that the fuzzer steers by the Python branches
taken; the C++ extension is not instrumented (that needs a build with
``-fsanitize=fuzzer-no-link``), so inputs that reach new C++ code but no new Python
branch look alike to it.

    .venv/bin/python bench/fuzz_api.py -max_total_time=900 -rss_limit_mb=4096 bench/fuzz-corpus
    .venv/bin/python bench/fuzz_api.py crash-<sha1>          # replays one input
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile

import atheris

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "python"))

with atheris.instrument_imports():
    import api_ops
    import numpy as np
    import topocoll as tc

#: Calls per input: enough for sequences (add a field, write it, edit, save).
MAX_CALLS = 24


class Bytes(api_ops.Chooser):
    """The choices of api_ops, taken from the fuzzer's bytes (0 once they run out)."""

    def __init__(self, data: bytes):
        self.fdp = atheris.FuzzedDataProvider(data)

    def integer(self, lo: int, hi: int) -> int:
        return int(self.fdp.ConsumeIntInRange(lo, hi))

    def exhausted(self) -> bool:
        return self.fdp.remaining_bytes() == 0


DIRECTORY = tempfile.mkdtemp(prefix="topocoll-fuzz-")


def one_input(data: bytes) -> None:
    choose = Bytes(data)
    c = api_ops.build(choose)
    if c is None or sum(c.counts) > 400:
        c = tc.grid(2, 2)
    state = api_ops.State(c, DIRECTORY)
    for _ in range(MAX_CALLS):
        if choose.exhausted():
            break
        op = choose.choice(api_ops.OPERATIONS)
        with np.errstate(all="ignore"):
            op(state, choose)
        state.check()


def main() -> None:
    atheris.Setup(sys.argv, one_input)
    try:
        atheris.Fuzz()
    finally:
        shutil.rmtree(DIRECTORY, ignore_errors=True)


if __name__ == "__main__":
    main()
