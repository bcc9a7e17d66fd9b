"""The example scripts run and say what they should."""

import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]


def run(script, *args, folder="rules"):
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples" / folder / script), *args], capture_output=True, text=True, check=True
    )
    return out.stdout


def test_moving_token_turns_on_the_sheet_and_circulates_on_the_tube():
    out = run("moving_token.py", "--steps", "45")
    sheet = [int(x) for x in re.search(r"sheet: (.*)", out).group(1).split()]
    tube = [int(x) for x in re.search(r"tube: (.*)", out).group(1).split()]
    assert sheet[:18] == list(range(2, 20)) and sheet[18] == 18 and sheet[36] == 0 and sheet[37] == 1
    assert tube == [(k + 1) % 20 for k in range(45)]


def test_life_glider_moves_a_cell_every_four_steps():
    out = run("life.py", "--steps", "20")
    assert "moved by 5 cells in x" in out


def test_springs_as_transformations_match_the_built_in_integrator():
    out = run("springs.py", "--steps", "100")
    difference = float(re.search(r"built-in: (\S+)", out).group(1))
    assert difference < 1e-12


def test_surgery_closes_the_curled_sheet_into_a_tube():
    out = run("surgery.py", folder="patches")
    assert "before: counts 126 267 182 40 betti 1 0 0 0 valid True" in out
    assert "merged 2 pairs of faces" in out
    assert "after: counts 120 260 180 40 betti 1 1 0 0 valid True" in out
    # Another size: the closed ring of 12 x 3 cubes.
    out = run("surgery.py", "--nx", "12", "--ny", "3", "--explain", folder="patches")
    assert "patch 'surgery'" in out and "merge(f1, f2)" in out
    assert "after: counts 96 216 156 36 betti 1 1 0 0 valid True" in out
