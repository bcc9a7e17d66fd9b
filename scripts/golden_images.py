"""Regenerates the golden images of tests/python/test_render.py (320 x 240 PNGs in
tests/python/golden/). Run after a deliberate change to how frames look, look at
the new pictures, and commit them with the change:

    .venv/bin/python scripts/golden_images.py
"""

from __future__ import annotations

import sys
from pathlib import Path

root = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(root / "tests" / "python"))

import topocoll as tc  # noqa: E402
from golden_scenes import SCENES  # noqa: E402


def main() -> None:
    out = root / "tests" / "python" / "golden"
    out.mkdir(exist_ok=True)
    renderer = tc.Renderer((320, 240), backend="osmesa")
    for name, scene in SCENES.items():
        image = scene(renderer)
        tc.save_png(image, out / f"{name}.png")
        print("wrote", out / f"{name}.png")


if __name__ == "__main__":
    main()
