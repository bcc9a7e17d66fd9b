"""The example scripts run and say what they should."""

import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]


def run(script, *args):
    out = subprocess.run([sys.executable, str(ROOT / "examples" / "rules" / script), *args],
                         capture_output=True, text=True, check=True)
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
