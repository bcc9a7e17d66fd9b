"""Parameter sweeps on Dask: a LocalCluster of 2 workers, failed runs kept, the table."""

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
import topocoll as tc
from topocoll import sweeps as sw

distributed = pytest.importorskip("distributed")
pd = pytest.importorskip("pandas")

FIXED = {"nx": 20, "ny": 2, "settle_steps": 50, "laps": 1}


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        yield c


def test_a_grid_on_two_workers_equals_the_runs_made_here_and_keeps_the_failed_one(cluster, tmp_path):
    with distributed.Client(cluster) as client:
        table = tc.sweep(
            "tube", {"k": [10.0, 5.0], "dt": [0.01, -1.0]}, fixed=FIXED, client=client, out=tmp_path / "sweep.h5"
        )
    assert list(table["run"]) == [0, 1, 2, 3]
    assert list(table["k"]) == [10.0, 10.0, 5.0, 5.0] and list(table["dt"]) == [0.01, -1.0, 0.01, -1.0]
    ok = table[table["error"] == ""]
    failed = table[table["error"] != ""]
    assert list(ok["run"]) == [0, 2] and list(failed["run"]) == [1, 3]
    assert all("dt = -1 must be finite and > 0" in e for e in failed["error"])
    assert ok["tube"].all() and set(ok["betti"]) == {"1,1,0,0"}
    # The same numbers as the same runs made in this process.
    for _, row in ok.iterrows():
        here = sw.run_one("tube", int(row["run"]), {**FIXED, "k": row["k"], "dt": row["dt"]})
        assert here["closure_step"] == row["closure_step"] and here["final_energy"] == row["final_energy"]
    assert int(ok["closure_step"].iloc[0]) == 7961
    import h5py

    with h5py.File(tmp_path / "sweep.h5") as f:
        assert list(f.attrs["columns"]) == list(table.columns)
        assert np.array_equal(f["k"][()], table["k"].to_numpy())
        assert [e.decode() for e in f["error"][()]] == list(table["error"])
    assert not list(tmp_path.glob("*.tmp*"))
    # Several runs per task (the failing one among them): the same table.
    batched = tc.sweep(
        "tube", {"k": [10.0, 5.0], "dt": [0.01, -1.0]}, fixed=FIXED, client=cluster.scheduler_address, runs_per_task=3
    )
    assert batched.drop(columns="seconds").equals(table.drop(columns="seconds"))


def test_a_list_of_runs_through_the_scheduler_address(cluster, tmp_path):
    runs = [{"seed": 1, "cells": 12}, {"seed": 2, "cells": 12}]
    table = tc.sweep(
        "growth",
        runs,
        fixed={"divide_every": 20, "growth_rate": 0.2},
        client=cluster.scheduler_address,
        out=tmp_path / "g.csv",
    )
    assert list(table["seed"]) == [1, 2] and (table["error"] == "").all()
    assert (table["cells"] >= 12).all() and set(table["betti"]) == {"1,0,0"}
    assert pd.read_csv(tmp_path / "g.csv")["cells"].tolist() == table["cells"].tolist()


def test_bad_sweeps_are_refused_before_anything_runs(cluster):
    with pytest.raises(ValueError, match="unknown scene 'fold'"):
        tc.sweep("fold", {"k": [1.0]}, client=cluster.scheduler_address)
    with pytest.raises(ValueError, match="grid axis 'k' must be a non-empty list"):
        tc.sweep("tube", {"k": 1.0}, client=cluster.scheduler_address)
    with pytest.raises(ValueError, match="threads_per_task"):
        tc.sweep("tube", {"k": [1.0]}, threads_per_task=0, client=cluster.scheduler_address)
    with pytest.raises(ValueError, match="runs_per_task"):
        tc.sweep("tube", {"k": [1.0]}, runs_per_task=0, client=cluster.scheduler_address)
    with pytest.raises(ValueError, match="cannot write"):
        sw._write(pd.DataFrame({"a": [1]}), "table.xls")


def test_the_command_runs_a_toml_sweep(cluster, tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text(
        'scene = "tube"\nout = "%s"\n[grid]\nk = [10.0, 5.0]\n[fixed]\nnx = 20\nny = 2\nsettle_steps = 10\n'
        % (tmp_path / "r.csv")
    )
    done = subprocess.run(
        [sys.executable, "-m", "topocoll", "sweep", str(spec), "--scheduler", cluster.scheduler_address],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert "7961" in done.stdout
    assert pd.read_csv(tmp_path / "r.csv")["closure_step"].tolist() == [7961, 5076]
    spec.write_text('scene = "tube"\n[grid]\nk = [10.0]\n[[runs]]\nk = 1.0\n')
    bad = subprocess.run([sys.executable, "-m", "topocoll", "sweep", str(spec)], capture_output=True, text=True)
    assert bad.returncode == 1 and "either [grid] or [[runs]]" in bad.stderr


def test_the_topocoll_command_runs_the_python_sweep(cluster, tmp_path):
    command = os.environ.get("TOPOCOLL_CLI") or shutil.which("topocoll")
    if not command:
        pytest.skip("no topocoll command")
    spec = tmp_path / "s.toml"
    spec.write_text('scene = "tube"\n[[runs]]\nk = 10.0\n[[runs]]\nk = 5.0\nmu = -1.0\n[fixed]\nnx = 20\nny = 2\n')
    # The command runs the Python of its environment: the one beside it, else the PATH's.
    env = {**os.environ, "PATH": os.path.dirname(sys.executable) + os.pathsep + os.environ["PATH"]}
    done = subprocess.run(
        [command, "sweep", str(spec), "--scheduler", cluster.scheduler_address, "--out", str(tmp_path / "r.h5")],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    # One run failed (a negative damping): the table has both, the status says so.
    assert done.returncode == 1
    assert "run 1 failed: ValueError" in done.stderr and "7961" in done.stdout
    assert (tmp_path / "r.h5").exists()
