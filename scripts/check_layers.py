#!/usr/bin/env python3
"""Layer check: every #include in src/ and include/ points down the module graph.

The graph is written once, here, and drawn in docs/architecture.md. A module may
include its own headers and those of the modules it depends on, directly or
through others (the closure of LAYERS). Public headers (include/topocoll/) include
only public headers. Each library module is mirrored in include/topocoll/<m>/,
src/<m>/, tests/cpp/<m>/ and docs/<m>.md.

Exit status 0 when the tree follows the rules, 1 with one line per violation.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

# module -> the modules it may use directly (the DAG of docs/architecture.md).
LAYERS: dict[str, list[str]] = {
    "core": [],
    "values": ["core"],
    "view": ["core"],
    "complex": ["values", "view"],
    "rewrite": ["complex"],
    "models": ["rewrite"],
    "dynamics": ["complex"],
    "io": ["complex"],
    "render": ["complex"],
    "scene": ["models", "dynamics", "io"],
    "lang": ["scene"],
}
# Applications above every layer: they may include anything.
APPLICATIONS = {"cli"}
# The umbrella header that includes every module.
UMBRELLA = "include/topocoll/topocoll.hpp"

INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.MULTILINE)


def closure(module: str) -> set[str]:
    seen: set[str] = set()
    stack = list(LAYERS[module])
    while stack:
        m = stack.pop()
        if m not in seen:
            seen.add(m)
            stack.extend(LAYERS[m])
    return seen


def module_of_file(path: Path, root: Path) -> str | None:
    parts = path.relative_to(root).parts
    if parts[0] == "src" and len(parts) > 2:
        return parts[1]
    if parts[:2] == ("include", "topocoll") and len(parts) > 3:
        return parts[2]
    return None


def module_of_include(target: str) -> str | None:
    parts = target.split("/")
    if parts[0] == "topocoll":
        parts = parts[1:]
    return parts[0] if len(parts) > 1 else None


def violations(root: Path) -> list[str]:
    found: list[str] = []
    allowed = {m: closure(m) | {m} for m in LAYERS}
    files = sorted(p for d in ("src", "include") for p in (root / d).rglob("*") if p.suffix in (".hpp", ".cpp", ".h"))
    for path in files:
        rel = path.relative_to(root).as_posix()
        if rel == UMBRELLA:
            continue
        module = module_of_file(path, root)
        if module is None:
            found.append(f"{rel}: not inside a module folder")
            continue
        if module not in LAYERS and module not in APPLICATIONS:
            found.append(f"{rel}: module '{module}' is not in the layer graph (scripts/check_layers.py)")
            continue
        public = rel.startswith("include/")
        text = path.read_text(encoding="utf-8")
        for match in INCLUDE.finditer(text):
            target = match.group(1)
            line = text.count("\n", 0, match.start()) + 1
            if public and not target.startswith("topocoll/"):
                found.append(f"{rel}:{line}: public header includes private '{target}'")
                continue
            used = module_of_include(target)
            if used is None or module in APPLICATIONS:
                continue
            if used not in allowed[module]:
                found.append(f"{rel}:{line}: {module} includes '{target}' from {used}, which is not below it")
    for module in LAYERS:
        for place in (f"include/topocoll/{module}", f"src/{module}", f"tests/cpp/{module}", f"docs/{module}.md"):
            if not (root / place).exists():
                found.append(f"{place}: missing (each module is mirrored in include/, src/, tests/cpp/, docs/)")
    return found


def main() -> int:
    root = Path(__file__).resolve().parent.parent
    problems = violations(root)
    for p in problems:
        print(p)
    if problems:
        print(f"layer check: {len(problems)} violation(s)")
        return 1
    print(f"layer check: {len(LAYERS)} modules, includes point down")
    return 0


if __name__ == "__main__":
    sys.exit(main())
