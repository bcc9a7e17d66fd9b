"""Parameter sweeps of the scenes on Dask (``distributed``): each parameter set is one
task, run on an embedded ``LocalCluster`` or on any Dask cluster, and the results are
gathered into one table.

Needs the optional dependencies: ``pip install .[distributed]`` (dask, distributed,
pandas). Run it as ``topocoll sweep FILE.toml`` or ``python -m topocoll sweep
FILE.toml``, or from Python::

    import topocoll as tc
    table = tc.sweep("tube", {"k": [5.0, 10.0], "dt": [0.01, 0.005]}, fixed={"nx": 20, "ny": 2})
"""

from __future__ import annotations

import argparse
import itertools
import os
import sys
import time
from collections.abc import Mapping, Sequence
from typing import Any, Callable

__all__ = ["SCENES", "grid", "run_batch", "run_one", "sweep", "main"]


_QUIET = 1 << 40  # steps between progress calls in a task: none but the phases'


def _tube(params: dict[str, Any], threads: int) -> dict[str, Any]:
    from .scene import TubeScene

    # Frames take the GIL; in a worker's thread, beside the worker's event loop, each
    # waits for the interpreter's switch interval (5 ms): only the phases' frames then.
    s = TubeScene(**params, threads=threads).run(every=_QUIET)
    return {
        "tube": bool(s["tube"]),
        "problem": str(s["problem"]),
        "closure_step": int(s["closure_step"]),
        "closure_time": float(s["closure_time"]),
        "final_energy": float(s["energy_settled"]),
        "betti": ",".join(str(b) for b in s["betti_after"]),
        "token_laps": int(s["token_laps"]),
    }


def _growth(params: dict[str, Any], threads: int) -> dict[str, Any]:
    from .scene import GrowthScene

    params = dict(params)
    cells = int(params.pop("cells", 100))
    max_steps = params.pop("max_steps", None)
    g = GrowthScene(**params, threads=threads)
    steps = g.run(cells, max_steps=max_steps, every=_QUIET)
    return {
        "steps": int(steps),
        "cells": int(g.cells),
        "divisions": int(g.stats["divisions"]),
        "final_energy": float(g.mechanics.diagnostics()["energy"]),
        "betti": ",".join(str(b) for b in g.complex.betti()),
    }


#: The scenes a sweep can run: name -> ``runner(parameters, threads) -> results``.
SCENES: dict[str, Callable[[dict[str, Any], int], dict[str, Any]]] = {"tube": _tube, "growth": _growth}


def grid(axes: Mapping[str, Sequence[Any]], fixed: Mapping[str, Any] | None = None) -> list[dict[str, Any]]:
    """Every combination of the values of ``axes`` (the first axis varies slowest), each
    with the ``fixed`` parameters added."""
    names = list(axes)
    for name in names:
        values = axes[name]
        if isinstance(values, (str, bytes)) or not isinstance(values, Sequence) or len(values) == 0:
            raise ValueError(f"sweep: grid axis '{name}' must be a non-empty list of values, got {values!r}")
    out = []
    for combination in itertools.product(*(axes[n] for n in names)):
        run = dict(fixed or {})
        run.update(zip(names, combination))
        out.append(run)
    return out


def run_one(scene: str, index: int, parameters: dict[str, Any], threads: int = 1) -> dict[str, Any]:
    """Runs one parameter set (a sweep's task): the row of the results table. A run
    that raises gives a row with its ``error`` (the others go on)."""
    row: dict[str, Any] = {"run": index, **parameters}
    start = time.perf_counter()
    try:
        row.update(SCENES[scene](dict(parameters), threads))
        row["error"] = ""
    except Exception as e:  # noqa: BLE001 - a failed run is a row of the table, not the end of the sweep
        row["error"] = f"{type(e).__name__}: {e}"
    row["seconds"] = time.perf_counter() - start
    return row


def run_batch(scene: str, batch: Sequence[tuple[int, dict[str, Any]]], threads: int = 1) -> list[dict[str, Any]]:
    """Runs several parameter sets, ``(index, parameters)``, as one task: the rows."""
    return [run_one(scene, i, p, threads) for i, p in batch]


def _connect(client: Any, workers: int | None) -> tuple[Any, Callable[[], None]]:
    """The client to use and how to release what this sweep made."""
    from distributed import Client, LocalCluster

    if client is None:
        n = workers or os.cpu_count() or 1
        # One thread per worker process: each task runs single-threaded, so the
        # workers do not oversubscribe the cores.
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
        made = Client(cluster)

        def close() -> None:
            made.close()
            cluster.close()

        return made, close
    if isinstance(client, str):
        made = Client(client)
        return made, made.close
    return client, lambda: None


def sweep(
    scene: str,
    parameters: Mapping[str, Sequence[Any]] | Sequence[Mapping[str, Any]],
    *,
    fixed: Mapping[str, Any] | None = None,
    client: Any = None,
    workers: int | None = None,
    threads_per_task: int = 1,
    runs_per_task: int | None = None,
    progress: bool = False,
    out: str | os.PathLike[str] | None = None,
) -> Any:
    """Runs ``scene`` ("tube" or "growth") once per parameter set, each as a Dask task,
    and returns the results as a pandas DataFrame, one row per run in the order given.

    ``parameters``: a grid (``{"k": [5, 10], "dt": [0.01, 0.005]}``: every combination)
    or a list of parameter dicts; ``fixed`` is added to every set. The keys are the
    scene's keyword arguments (``TubeScene``: nx, ny, k, mu, dt, integrator, ...;
    ``GrowthScene``: seed, growth_rate, ..., and ``cells``, the size to grow to).

    ``client``: None for an embedded ``LocalCluster`` of ``workers`` processes (all
    cores by default), a scheduler address (``"tcp://host:8786"``), or a
    ``distributed.Client`` (any cluster: dask-jobqueue's ``SLURMCluster``, ...).
    Each task runs with ``threads_per_task`` engine threads (1 by default), and
    ``runs_per_task`` runs one after the other (default: the runs over four tasks per
    worker thread, so that short runs do not pay Dask's cost per task, about 10% of a
    0.3 s run here, while the tasks still balance the workers).

    Columns: ``run``, the parameters, the scene's results (tube: ``tube``, ``problem``,
    ``closure_step``, ``closure_time``, ``final_energy``, ``betti``, ``token_laps``;
    growth: ``steps``, ``cells``, ``divisions``, ``final_energy``, ``betti``),
    ``error`` ("" when the run succeeded: a failed run keeps its row) and ``seconds``
    (wall time of the run). ``out``: also written to ``.h5`` (HDF5, one dataset per
    column), ``.parquet`` (needs pyarrow) or ``.csv``, through a temporary file.
    ``progress``: a tqdm bar over the tasks. Ctrl-C cancels the tasks left.
    """
    import pandas as pd
    from distributed import as_completed

    if scene not in SCENES:
        raise ValueError(f"sweep: unknown scene '{scene}' (one of {', '.join(SCENES)})")
    if threads_per_task < 1:
        raise ValueError(f"sweep: threads_per_task = {threads_per_task} must be >= 1")
    if runs_per_task is not None and runs_per_task < 1:
        raise ValueError(f"sweep: runs_per_task = {runs_per_task} must be >= 1")
    if isinstance(parameters, Mapping):
        runs = grid(parameters, fixed)
    else:
        runs = [{**(fixed or {}), **p} for p in parameters]
    if not runs:
        raise ValueError("sweep: no parameter sets")
    dask_client, release = _connect(client, workers)
    rows: list[dict[str, Any] | None] = [None] * len(runs)
    bar = None
    if progress:
        from tqdm.auto import tqdm  # type: ignore[import-untyped]

        bar = tqdm(total=len(runs), unit="run")
    try:
        per_task = runs_per_task or max(1, -(-len(runs) // (4 * max(1, sum(dask_client.nthreads().values())))))
        items = list(enumerate(runs))
        batches = [items[k : k + per_task] for k in range(0, len(runs), per_task)]
        futures = [dask_client.submit(run_batch, scene, b, threads_per_task, pure=False) for b in batches]
        batch_of = {f.key: b for f, b in zip(futures, batches)}
        try:
            for future in as_completed(futures):
                batch = batch_of[future.key]
                try:
                    for row in future.result():
                        rows[row["run"]] = row
                except Exception as e:  # noqa: BLE001 - a worker lost with its task
                    for i, p in batch:
                        rows[i] = {"run": i, **p, "error": f"{type(e).__name__}: {e}", "seconds": float("nan")}
                if bar is not None:
                    bar.update(len(batch))
        except KeyboardInterrupt:
            dask_client.cancel(futures)
            raise
    finally:
        if bar is not None:
            bar.close()
        release()
    table = pd.DataFrame([r for r in rows if r is not None])
    if out is not None:
        _write(table, os.fspath(out))
    return table


def _write(table: Any, path: str) -> None:
    """Writes the table through a temporary name, renamed when complete."""
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        if path.endswith(".h5") or path.endswith(".hdf5"):
            import h5py
            import numpy as np
            import pandas as pd

            with h5py.File(tmp, "w") as f:
                f.attrs["columns"] = list(table.columns)
                for name in table.columns:
                    column = table[name]
                    if pd.api.types.is_numeric_dtype(column) or pd.api.types.is_bool_dtype(column):
                        f.create_dataset(name, data=column.to_numpy())
                    else:  # text, or values a failed run left missing: as strings, "" when missing
                        text = ["" if pd.isna(x) else str(x) for x in column]
                        f.create_dataset(name, data=np.array(text, dtype=h5py.string_dtype()))
        elif path.endswith(".parquet"):
            table.to_parquet(tmp)
        elif path.endswith(".csv"):
            table.to_csv(tmp, index=False)
        else:
            raise ValueError(f"sweep: cannot write '{path}': use .h5, .parquet or .csv")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def main(argv: Sequence[str] | None = None) -> int:
    """``topocoll sweep FILE.toml``: see docs/scene.md ("Sweeps")."""
    import tomllib

    parser = argparse.ArgumentParser(prog="topocoll sweep", description="Run a parameter sweep of a scene on Dask")
    parser.add_argument("file", help="the sweep, a TOML file (scene, [grid] or [[runs]], [fixed], out, workers)")
    parser.add_argument("--scheduler", help="a Dask scheduler address (default: an embedded LocalCluster)")
    parser.add_argument("--workers", type=int, help="workers of the embedded LocalCluster (default: every core)")
    parser.add_argument("--out", help="the results table (.h5, .parquet, .csv); overrides the file's `out`")
    args = parser.parse_args(argv)
    try:
        with open(args.file, "rb") as f:
            spec = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        print(f"topocoll sweep: error: {args.file}: {e}", file=sys.stderr)
        return 1
    unknown = set(spec) - {"scene", "grid", "runs", "fixed", "out", "workers", "threads_per_task", "scheduler"}
    if unknown:
        print(f"topocoll sweep: error: {args.file}: unknown keys {sorted(unknown)}", file=sys.stderr)
        return 1
    if ("grid" in spec) == ("runs" in spec):
        print(f"topocoll sweep: error: {args.file}: give either [grid] or [[runs]]", file=sys.stderr)
        return 1
    try:
        table = sweep(
            spec.get("scene", "tube"),
            spec["grid"] if "grid" in spec else spec["runs"],
            fixed=spec.get("fixed"),
            client=args.scheduler or spec.get("scheduler"),
            workers=args.workers or spec.get("workers"),
            threads_per_task=int(spec.get("threads_per_task", 1)),
            progress=sys.stderr.isatty(),
            out=args.out or spec.get("out"),
        )
    except (ValueError, TypeError) as e:
        print(f"topocoll sweep: error: {e}", file=sys.stderr)
        return 1
    with_errors = table[table["error"] != ""]
    print(table.to_string(index=False))
    for _, row in with_errors.iterrows():
        print(f"run {row['run']} failed: {row['error']}", file=sys.stderr)
    return 1 if len(with_errors) else 0
