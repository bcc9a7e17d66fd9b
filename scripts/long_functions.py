#!/usr/bin/env python3
"""Lists the longest function bodies of the C++ tree (src/, include/, python/src/).

A heuristic without a parser: a body is a brace block that opens on a line ending a
signature (`) {`, `) const {`, `) override {`, ...) and its length is counted in
lines from the signature to the closing brace. Lambdas inside a function count with
it. Usage: scripts/long_functions.py [--top N] [--over LINES]
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OPENS_BODY = re.compile(r"\)\s*(const\s*)?(noexcept\s*)?(override\s*)?(final\s*)?(->\s*[\w:<>, ]+)?\s*\{\s*$")
NOT_FUNCTION = re.compile(r"^\s*(if|for|while|switch|catch|else|do)\b|\[[^\]]*\]\s*\(|=\s*\[|^\s*\}?\s*else")


def bodies(path: Path) -> list[tuple[int, int, str]]:
    lines = path.read_text(encoding="utf-8").splitlines()
    found = []
    i = 0
    while i < len(lines):
        line = lines[i]
        if OPENS_BODY.search(line) and not NOT_FUNCTION.search(line):
            start = i
            while start > 0 and not re.search(r"[;{}]\s*$|^\s*$|^\s*//|^\s*#", lines[start - 1]):
                start -= 1
            depth = 0
            j = i
            while j < len(lines):
                code = re.sub(r'"(\\.|[^"\\])*"|\'(\\.|[^\'\\])*\'|//.*$', "", lines[j])
                depth += code.count("{") - code.count("}")
                if depth <= 0:
                    break
                j += 1
            name = re.sub(r"\s+", " ", " ".join(x.strip() for x in lines[start : i + 1]))[:100]
            found.append((j - start + 1, start + 1, name))
            i = j + 1
            continue
        i += 1
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--top", type=int, default=15)
    parser.add_argument("--over", type=int, default=0)
    args = parser.parse_args()
    rows = []
    for d in ("src", "include", "python/src"):
        for path in sorted((ROOT / d).rglob("*")):
            if path.suffix in (".cpp", ".hpp"):
                rows += [(n, f"{path.relative_to(ROOT)}:{line}", name) for n, line, name in bodies(path)]
    rows.sort(reverse=True)
    for n, where, name in rows[: args.top]:
        if n > args.over:
            print(f"{n:5d}  {where}  {name}")


if __name__ == "__main__":
    main()
