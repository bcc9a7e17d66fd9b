"""Remakes docs/flagship.png, the key frame the README shows (the token half way
round the tube), from the flagship scene at 640 x 360:

    .venv/bin/python scripts/docs_picture.py
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from topocoll.pictures import flagship

root = Path(__file__).resolve().parent.parent
with tempfile.TemporaryDirectory() as d:
    written = flagship(Path(d), size=(640, 360))
    shutil.copyfile(written["token_half_way"], root / "docs" / "flagship.png")
print("wrote", root / "docs" / "flagship.png")
