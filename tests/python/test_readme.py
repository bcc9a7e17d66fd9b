"""The README's samples are the code the tests run, so they cannot drift."""

import os
import pathlib
import re

import meshio
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]


def block(language):
    text = (ROOT / "README.md").read_text()
    return re.search(rf"```{language}\n(.*?)```", text, re.S).group(1)


def test_cpp_sample_is_the_consumer_example():
    assert block("cpp") == (ROOT / "examples" / "consumer" / "sheet_summary.cpp").read_text()


def test_python_sample_runs(tmp_path, capsys):
    cube = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    meshio.write(tmp_path / "part.vtu", meshio.Mesh(cube, [("hexahedron", np.arange(8)[None, :])]))
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        exec(compile(block("python"), "README.md", "exec"), {})
    finally:
        os.chdir(cwd)
    out = capsys.readouterr().out
    assert "(126, 267, 182, 40) (1, 0, 0, 0)" in out
    assert "39" in out and "(1, 1, 0, 0)" in out
    assert "7965" in out
    assert "9750 102 (206, 307, 102) (1, 0, 0)" in out
    assert (tmp_path / "tube.h5").exists()


def test_mgs_sample_is_the_token_example():
    assert block("mgs") == (ROOT / "examples" / "mgs" / "token.mgs").read_text()
