#!/usr/bin/env python3
"""The type stub of the extension module, python/topocoll/_core.pyi.

Generated from the built module (pybind11-stubgen) so that the shipped py.typed is
true to the binding:
  scripts/stubs.py           write python/topocoll/_core.pyi
  scripts/stubs.py --check   exit 1 if the committed stub differs from the module
"""

from __future__ import annotations

import difflib
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STUB = ROOT / "python" / "topocoll" / "_core.pyi"


def generate() -> str:
    with tempfile.TemporaryDirectory() as out:
        subprocess.run(
            [
                sys.executable,
                "-m",
                "pybind11_stubgen",
                "topocoll._core",
                "--output-dir",
                out,
                "--numpy-array-use-type-var",
            ],
            check=True,
            capture_output=True,
            text=True,
        )
        text = (Path(out) / "topocoll" / "_core.pyi").read_text()
    # ruff formats the committed file; the comparison is on the formatted text.
    formatted = subprocess.run(
        [str(Path(sys.executable).parent / "ruff"), "format", "--stdin-filename", str(STUB), "-"],
        input=text,
        check=True,
        capture_output=True,
        text=True,
    )
    return formatted.stdout


def main() -> int:
    text = generate()
    if "--check" in sys.argv[1:]:
        committed = STUB.read_text() if STUB.exists() else ""
        if committed != text:
            sys.stdout.writelines(
                difflib.unified_diff(committed.splitlines(True), text.splitlines(True), str(STUB), "generated")
            )
            print("_core.pyi is out of date: run scripts/stubs.py")
            return 1
        return 0
    STUB.write_text(text)
    print(f"wrote {STUB.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
