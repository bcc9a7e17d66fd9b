"""A run killed with SIGKILL keeps its flushed frames: `topocoll tube --out run.h5
--flush 0` killed once its series exists leaves a readable series whose frames equal
the first frames of an uninterrupted run. bench/bench_killed_runs.py kills at random
moments; here the kills come after the first, second and third flush."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from topocoll.pictures import series_frames

h5py = pytest.importorskip("h5py")
CLI = os.environ.get("TOPOCOLL_CLI") or shutil.which("topocoll")
pytestmark = pytest.mark.skipif(not CLI, reason="no topocoll command: set TOPOCOLL_CLI or pip install .")


def tube(out: Path) -> list[str]:
    assert CLI
    return [CLI, "tube", "--nx", "12", "--ny", "1", "--every", "20", "--flush", "0", "--out", str(out)]


def frame_count(path: Path) -> int:
    try:
        with h5py.File(path, "r") as f:
            return len(f["frames"])
    except OSError:  # not there yet
        return 0


def points(path: Path) -> list[np.ndarray]:
    return [c.points() for _, c in series_frames(path)]


@pytest.fixture(scope="module")
def whole(tmp_path_factory: pytest.TempPathFactory) -> list[np.ndarray]:
    """The frames of the uninterrupted run."""
    reference = tmp_path_factory.mktemp("reference") / "run.h5"
    subprocess.run(tube(reference), check=True, stdout=subprocess.DEVNULL, timeout=120)
    return points(reference)


@pytest.mark.parametrize("kill_after", [1, 2, 3])
def test_a_killed_run_keeps_every_flushed_frame(tmp_path: Path, whole: list[np.ndarray], kill_after: int) -> None:
    run = tmp_path / "killed" / "run.h5"
    run.parent.mkdir()
    child = subprocess.Popen(tube(run), stdout=subprocess.DEVNULL)
    try:
        while frame_count(run) < kill_after and child.poll() is None:
            time.sleep(0.001)
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait()
    with h5py.File(run, "r") as f:
        status = f.attrs["status"].decode()
    kept = points(run)
    assert len(kept) >= kill_after
    assert status == ("complete" if len(kept) == len(whole) else "running")
    for got, want in zip(kept, whole):
        assert np.array_equal(got, want)
    # The sidecar follows the HDF5 file: a kill between the two leaves it behind (or,
    # at the first flush, not yet written), never ahead.
    sidecar = run.with_suffix(".xdmf")
    listed = sidecar.read_text().count('<Grid Name="frame_') if sidecar.exists() else 0
    assert listed <= len(kept)


def test_a_finished_run_is_complete_and_leaves_no_working_copy(tmp_path: Path) -> None:
    run = tmp_path / "run.h5"
    subprocess.run(tube(run), check=True, stdout=subprocess.DEVNULL, timeout=120)
    with h5py.File(run, "r") as f:
        assert f.attrs["status"] == b"complete"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.h5", "run.xdmf"]


SAVER = """
import sys, topocoll as tc
small, large = tc.sheet(2, 1), tc.sheet(60, 30)
print("ready", flush=True)
while True:
    for c in (small, large):
        c.save(sys.argv[1])
"""


@pytest.mark.parametrize("after", [0.05, 0.2, 0.5])
def test_a_save_killed_at_any_moment_leaves_the_old_file_or_the_new(tmp_path: Path, after: float) -> None:
    import sys

    import topocoll as tc

    path = tmp_path / "state.h5"
    child = subprocess.Popen([sys.executable, "-c", SAVER, str(path)], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout is not None and child.stdout.readline() == "ready\n"
        while not path.exists():
            time.sleep(0.001)
        time.sleep(after)
    finally:
        child.send_signal(signal.SIGKILL)
        child.communicate()
    c = tc.load(path)
    assert c.is_valid()
    assert c.counts in (tc.sheet(2, 1).counts, tc.sheet(60, 30).counts)
