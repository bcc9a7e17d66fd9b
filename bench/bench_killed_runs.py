"""Killed runs lose nothing: `topocoll tube --out run.h5` killed with SIGKILL at
random moments. Each killed run's series, if it exists, must be readable and hold
frames that equal the first frames of an uninterrupted run bit for bit; its XDMF
sidecar must name only frames the HDF5 file holds. Also the cost of flushing: the
same run with flushes every frame and at close only.

    python bench/bench_killed_runs.py [--kills 20] [--nx 20] [--ny 2] [--every 10] [--flush 0] [--seed 1]
"""

from __future__ import annotations

import argparse
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from statistics import median

import h5py
import numpy as np


def command(cli: str, out: Path, args: argparse.Namespace, flush: float) -> list[str]:
    return [cli, "tube", "--nx", str(args.nx), "--ny", str(args.ny), "--every", str(args.every),
            "--flush", str(flush), "--out", str(out)]  # fmt: skip


def datasets_of(group: h5py.Group) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {k: np.asarray(v) for k, v in group.attrs.items()}

    def take(key: str, obj: object) -> None:
        if isinstance(obj, h5py.Dataset):
            out[key] = obj[()]

    group.visititems(take)
    return out


def frames_of(path: Path) -> list[dict[str, np.ndarray]]:
    """Every frame's datasets and attributes, and its topology's connectivity, in order."""
    out = []
    with h5py.File(path, "r") as f:
        for name in sorted(f["frames"], key=int):
            frame = datasets_of(f["frames"][name])
            k = str(int(frame["topology"]))
            frame["connectivity"] = f["topologies"][k]["connectivity"][()]
            out.append(frame)
    return out


def status_of(path: Path) -> str:
    with h5py.File(path, "r") as f:
        s = f.attrs["status"]
        return s.decode() if isinstance(s, bytes) else str(s)


def xdmf_frames(path: Path, h5: Path) -> int:
    """Frames the sidecar lists (0 when a kill came between the first flush's two
    files); each dataset it names must be in the HDF5 file."""
    if not path.exists():
        return 0
    text = path.read_text()
    with h5py.File(h5, "r") as f:
        for ref in re.findall(r">([^<>:]+\.h5):([^<>]+)</DataItem>", text):
            if ref[1] not in f:
                raise AssertionError(f"{path} names {ref[1]}, which {h5.name} lacks")
    return text.count('<Grid Name="frame_')


def check_killed(run: Path, reference: list[dict[str, np.ndarray]]) -> tuple[int, int, str]:
    """(frames in the HDF5 file, frames in the XDMF, status); raises if anything is wrong."""
    if not run.exists():
        if run.with_suffix(".xdmf").exists():
            raise AssertionError("an XDMF sidecar without its HDF5 file")
        return 0, 0, "absent"
    frames = frames_of(run)
    if len(frames) > len(reference):
        raise AssertionError(f"{len(frames)} frames, more than the whole run's {len(reference)}")
    for n, (got, want) in enumerate(zip(frames, reference)):
        if got.keys() != want.keys():
            raise AssertionError(f"frame {n}: datasets {sorted(got)} instead of {sorted(want)}")
        for key in want:
            if not np.array_equal(got[key], want[key]):
                raise AssertionError(f"frame {n}: '{key}' differs from the uninterrupted run")
    listed = xdmf_frames(run.with_suffix(".xdmf"), run)
    if not (len(frames) * 8) // 9 - 1 <= listed <= len(frames) and not (listed == 0 and len(frames) == 1):
        raise AssertionError(f"the XDMF lists {listed} of {len(frames)} frames")
    return len(frames), listed, status_of(run)


def timed_run(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--kills", type=int, default=20)
    p.add_argument("--nx", type=int, default=20)
    p.add_argument("--ny", type=int, default=2)
    p.add_argument("--every", type=int, default=10)
    p.add_argument("--flush", type=float, default=0.0, help="seconds between flushes of the killed runs")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--repeats", type=int, default=3, help="runs per flushing cost figure")
    p.add_argument("--cli", default=os.environ.get("TOPOCOLL_CLI") or shutil.which("topocoll") or "topocoll")
    args = p.parse_args()
    rng = random.Random(args.seed)

    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        ref_path = work / "reference.h5"
        whole = median(timed_run(command(args.cli, ref_path, args, args.flush)) for _ in range(args.repeats))
        at_close = median(timed_run(command(args.cli, work / "c.h5", args, 1e9)) for _ in range(args.repeats))
        reference = frames_of(ref_path)
        print(f"tube {args.nx}x{args.ny}, a frame every {args.every} steps: {len(reference)} frames")
        print(f"flush every {args.flush} s: {whole:.2f} s; at close only: {at_close:.2f} s "
              f"(ratio {whole / at_close:.2f})")  # fmt: skip
        print(f"\n{'kill at':>8} {'h5 frames':>10} {'xdmf':>6} {'status':>9} {'leftover':>9}")
        recovered, failures, leftovers = [], 0, 0
        for i in range(args.kills):
            run_dir = work / f"kill{i}"
            run_dir.mkdir()
            run = run_dir / "run.h5"
            at = rng.uniform(0.02, 1.0) * whole
            child = subprocess.Popen(command(args.cli, run, args, args.flush), stdout=subprocess.DEVNULL)
            time.sleep(at)
            child.send_signal(signal.SIGKILL)
            child.wait()
            left = [q.name for q in run_dir.iterdir() if q.name.startswith(".run.h5.tmp-")]
            leftovers += len(left)
            try:
                frames, listed, status = check_killed(run, reference)
                recovered.append(frames)
            except Exception as e:  # reported, counted, and the run goes on
                failures += 1
                frames, listed, status = -1, -1, f"BAD: {e}"
            print(f"{at:7.2f}s {frames:>10} {listed:>6} {status:>9} {len(left):>9}")
        whole_kills = sum(1 for n in recovered if n > 0)
        print(f"\n{args.kills} kills: {whole_kills} left a series, {args.kills - whole_kills - failures} none yet, "
              f"{failures} bad; {sum(recovered)} frames recovered, all equal to the uninterrupted run's")  # fmt: skip
        print(f"working copies left by the kills: {leftovers} (removed by the next series on the same path)")
        print("goal: 0 bad (every series readable, every frame up to the last flush kept)")
        return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
