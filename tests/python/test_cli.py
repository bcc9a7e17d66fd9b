"""The topocoll command: its help, its subcommands and how it refuses bad arguments.

Runs the command named by $TOPOCOLL_CLI (e.g. build/cpp/topocoll) or the one on PATH
(which `pip install .` installs).
"""

from __future__ import annotations

import os
import shutil
import subprocess

import pytest

CLI = os.environ.get("TOPOCOLL_CLI") or shutil.which("topocoll")
pytestmark = pytest.mark.skipif(
    not CLI,
    reason="no topocoll command: set TOPOCOLL_CLI=build/cpp/topocoll or pip install .",
)

SUBCOMMANDS = {
    "demo": ["--out"],
    "tube": ["--nx", "--check-every", "--settle", "--laps", "--max-steps", "--every", "--flush"],
    "fold": ["--nx", "--ny", "--dim", "--dt", "--integrator", "--steps", "--max-steps"],
    "grow": ["--cells", "--rate", "--division-area", "--divide-every", "--out", "--every"],
    "sweep": ["FILE", "--scheduler", "--workers", "--out"],
    "info": ["FILE"],
    "render": ["FILE", "--out", "--color-by", "--colormap", "--size", "--view", "--orthographic", "--backend"],
    "movie": ["SERIES", "--out", "--color-by", "--size", "--fps"],
    "build": ["sheet", "ring", "tube", "grid"],
    "build sheet": ["NX", "NY", "--a", "--out"],
    "build ring": ["N", "--a", "--out"],
    "build tube": ["N", "NY", "--a", "--out"],
    "build grid": ["NX", "NY", "--a", "--out"],
}


def topocoll(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([CLI, *args], capture_output=True, text=True, timeout=120, cwd=cwd)


def test_version():
    r = topocoll("--version")
    assert r.returncode == 0
    assert r.stdout.startswith("topocoll ")


def test_help_lists_the_subcommands_and_the_exit_statuses():
    r = topocoll("--help")
    assert r.returncode == 0
    for name in ("demo", "tube", "fold", "grow", "info", "build"):
        assert name in r.stdout
    assert "Exit status" in r.stdout


def test_no_subcommand_prints_the_usage_and_exits_2():
    r = topocoll()
    assert r.returncode == 2
    assert "fold" in r.stderr


@pytest.mark.parametrize("command", sorted(SUBCOMMANDS))
def test_each_subcommand_has_help(command):
    r = topocoll(*command.split(), "--help")
    assert r.returncode == 0, r.stderr
    assert f"topocoll {command}" in r.stdout
    for option in SUBCOMMANDS[command]:
        assert option in r.stdout


def test_fold_help_lists_the_engines_integrators():
    r = topocoll("fold", "--help")
    for name in ("paper_euler", "symplectic_euler", "verlet", "rk4", "dopri5"):
        assert name in r.stdout


def test_build_then_info(tmp_path):
    r = topocoll("build", "sheet", "3", "2", "--out", "tmp.h5", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "tmp.h5").exists()
    r = topocoll("info", "tmp.h5", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    # sheet(3, 2): V = 2*4*3, E = 2*3*3 + 2*4*2 + 4*3, F = 2*6 + 3*3 + 4*2, C = 6.
    assert "counts 24 46 29 6" in r.stdout
    assert "betti 1 0 0 0" in r.stdout


def test_fold_a_fixed_number_of_steps():
    r = topocoll("fold", "--nx", "4", "--ny", "1", "--steps", "10")
    assert r.returncode == 0, r.stderr
    assert "fold 4x1 (3D), paper_euler dt=0.01: 10 steps" in r.stdout
    assert "not closed" in r.stdout


def test_tube_in_single_precision_closes():
    r = topocoll("tube", "--nx", "8", "--ny", "1", "--integrator", "symplectic_euler", "--precision", "float32")
    assert r.returncode == 0, r.stderr
    assert "the tube closed" in r.stdout
    r = topocoll("fold", "--nx", "4", "--steps", "3", "--integrator", "implicit_euler", "--precision", "float32")
    assert r.returncode == 1
    assert "float32 is for the explicit integrators" in r.stderr


def test_tube_on_a_small_sheet_closes(tmp_path):
    r = topocoll("tube", "--nx", "8", "--ny", "1", "--out", "run.h5", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("tube 8x1 (3D)")
    assert "the tube closed" in r.stdout
    assert "1 lap back to its start" in r.stdout
    assert "trajectory:" in r.stdout
    assert (tmp_path / "run.h5").exists()


def test_grow_writes_a_series_paraview_opens(tmp_path):
    r = topocoll("grow", "--cells", "12", "--rate", "0.2", "--out", "grow.h5", "--every", "200", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "valid: yes" in r.stdout
    assert "betti 1 0 0" in r.stdout
    assert (tmp_path / "grow.h5").exists()
    xdmf = (tmp_path / "grow.xdmf").read_text()
    assert "Quadrilateral" in xdmf and "grow.h5" in xdmf


def test_grow_that_does_not_reach_its_cells_exits_1():
    r = topocoll("grow", "--cells", "1000", "--max-steps", "10")
    assert r.returncode == 1
    assert "did not reach 1000 cells" in r.stdout


def test_tube_that_does_not_close_exits_1():
    r = topocoll("tube", "--nx", "8", "--ny", "1", "--max-steps", "10")
    assert r.returncode == 1
    assert "did not close" in r.stdout


@pytest.mark.parametrize(
    "args, named",
    [
        (["--bogus"], "--bogus"),
        (["nonsense"], "nonsense"),
    ],
)
def test_unknown_subcommand_or_top_level_option_exits_2(args, named):
    r = topocoll(*args)
    assert r.returncode == 2
    assert named in r.stderr


@pytest.mark.parametrize(
    "args, named",
    [
        (["fold", "--bogus", "3"], "unknown option --bogus"),
        (["tube", "--steps", "3"], "unknown option --steps"),
        (["fold", "5"], "unexpected argument '5'"),
        (["build", "cone", "3", "--out", "x.h5"], "unknown subcommand 'cone'"),
        (["build", "sheet", "3", "2", "4", "--out", "x.h5"], "unexpected argument '4'"),
    ],
)
def test_unknown_options_and_extra_arguments_are_refused(args, named, tmp_path):
    r = topocoll(*args, cwd=tmp_path)
    assert r.returncode == 1
    assert named in r.stderr
    assert not (tmp_path / "x.h5").exists()


@pytest.mark.parametrize(
    "args, named",
    [
        (["fold", "--dt", "-1"], "--dt"),
        (["fold", "--dt", "nan"], "--dt"),
        (["fold", "--nx", "0"], "--nx"),
        (["fold", "--nx", "3.5"], "--nx"),
        (["fold", "--integrator", "nope"], "--integrator"),
        (["fold", "--dim", "4"], "--dim"),
        (["fold", "--steps", "-2"], "--steps"),
        (["tube", "--every", "0"], "--every"),
        (["tube", "--check-every", "0"], "--check-every"),
        (["tube", "--precision", "half"], "--precision"),
        (["build", "ring", "2", "--out", "x.h5"], "N"),
        (["build", "sheet", "3", "2", "--a", "0", "--out", "x.h5"], "--a"),
        (["build", "sheet", "3", "2"], "--out"),
        (["info", "missing.h5"], "missing.h5"),
    ],
)
def test_bad_values_are_refused_naming_the_option(args, named, tmp_path):
    r = topocoll(*args, cwd=tmp_path)
    assert r.returncode == 1
    assert named in r.stderr
    assert "--help" in r.stderr
    assert not (tmp_path / "x.h5").exists()
