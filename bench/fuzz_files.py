"""A fuzzer for the file readers: topocoll.load (HDF5 state files), topocoll.read_mesh
(meshio) and the engine's own .obj/.off reader (topocoll.io.read_mesh_text, what MGS
`load` and the CLI use).

It saves valid seeds (a 3D sheet, the tube, a complex with a field of every type and
declared record types, 2D grids, a ring and an icosahedron, a 1D line, .obj and .off
meshes), writes mutated copies with a seeded RNG (bytes, and structures edited with
h5py: bench/fuzz_mutations.py) and loads each in one long-lived worker process, which
is restarted after a crash; a time limit per file detects hangs. Every outcome is one
of:

  loaded     the file loaded, is_valid() and every field, table and the round trip
             through save work
  refused    an allowed exception (OSError for every reader: the documented
             contract) whose message names the file and the place (dataset,
             attribute or line)
  unclear    an allowed exception whose message does not name the place (a bug)
  exception  any other exception (a bug)
  invalid    loaded, but is_valid() is false or using it fails (a bug)
  crash      the worker died from a signal (a bug)
  hang       no answer within --timeout seconds (a bug)

    .venv/bin/python bench/fuzz_files.py [--count 10000] [--seed 1] [--seconds 0]
        [--keep DIR] [--timeout 20] [--write-corpus DIR [--corpus-size 300]]

--keep DIR keeps every file of a bug outcome (and the worker's stderr of crashes);
--seconds stops after that long; --write-corpus writes a regression corpus (files and
manifest.json, tests/python/test_malformed_files.py reads it) instead of fuzzing.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import resource
import select
import shutil
import subprocess
import sys
import tempfile
import time
import traceback
from collections import Counter, defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

OUTCOMES = ["loaded", "refused", "unclear", "exception", "invalid", "crash", "hang"]
BUGS = {"unclear", "exception", "invalid", "crash", "hang"}
# What each reader documents: OSError naming the file and the dataset (load), the file
# and the line (read_mesh_text), the file (read_mesh).
ALLOWED = {"load": (OSError,), "read_mesh": (OSError,), "read_mesh_text": (OSError,)}


@dataclass
class Seed:
    name: str
    path: Path
    reader_kind: str  # "state" or "text"
    dimension: int


# -- seeds -----------------------------------------------------------------------------


def _every_field_type(c: Any) -> None:
    import numpy as np
    import topocoll as tc

    D = c.dimension
    c.add_field(0, "mass", "float64", default=1.5)
    c.add_field(0, "tag", "int64")[:] = np.arange(c.count(0))
    c.add_field(1, "active", "bool", present=False)
    c.set_value(1, 0, "active", True)
    c.add_field(0, "v2", "vec2")[:] = 0.25
    c.add_field(0, "v3", "vec3")[:] = np.arange(3 * c.count(0)).reshape(-1, 3)
    c.add_field(D, "v16", "vec16")[:] = 1.0
    for k in range(D + 1):
        c.add_field(D, f"ref{k}", f"cell{k}")[:] = 0
    c.add_field(D, "state", "symbol", default=tc.Symbol("cell"))
    c.set_value(D, 0, "state", tc.Symbol("token"))
    c.declare_record("Vertex", {"px": "float64", "mass": "float64"})
    c.declare_record("Cell", {"state": "symbol", "v16": "vec16", f"ref{D}": f"cell{D}"})
    c.set_policy(0, "mass", merge="sum", split="divide")


def _obj_text(c: Any) -> str:
    # One vt and vn per vertex (meshio requires as many as there are points), corners as
    # v/vt/vn; meshio reads triangles only, so only the icosahedron loads through it.
    pts = c.points()
    lines = ["# topocoll fuzz seed", "o seed"]
    lines += ["v " + " ".join(repr(float(x)) for x in p) for p in pts]
    lines += ["vt 0 0"] * len(pts) + ["vn 0 0 1"] * len(pts)
    for f in range(c.count(2)):
        lines.append("f " + " ".join(f"{v + 1}/{v + 1}/{v + 1}" for v in c.vertices_of(2, f)))
    return "\n".join(lines) + "\n"


def _off_text(c: Any) -> str:
    pts = c.points()
    lines = ["OFF", f"{c.count(0)} {c.count(2)} {c.count(1)}"]
    lines += [" ".join(repr(float(x)) for x in p) for p in pts]
    for f in range(c.count(2)):
        vs = list(c.vertices_of(2, f))
        lines.append(f"{len(vs)} " + " ".join(str(v) for v in vs))
    return "\n".join(lines) + "\n"


def _as_version_1(source: Path, out: Path) -> Path:
    """A format-version-1 file: the same state with variable-length strings."""
    import h5py
    import numpy as np

    shutil.copyfile(source, out)
    with h5py.File(out, "a") as f:
        objects = [f] + [f[p] for p in _all_datasets(f)]
        for obj in objects:
            for k in list(obj.attrs):
                if isinstance(obj.attrs[k], bytes):
                    obj.attrs[k] = obj.attrs[k].decode()  # h5py writes a str variable-length
        for path in _all_datasets(f):
            if f[path].dtype.kind == "S":
                data = [x.decode() for x in f[path][()]]
                del f[path]
                f.create_dataset(path, data=np.array(data, dtype=object), dtype=h5py.string_dtype())
        f.attrs["format_version"] = np.int64(1)
    return out


def _all_datasets(f: Any) -> list[str]:
    import h5py

    names: list[str] = []
    f.visititems(lambda name, obj: names.append(name) if isinstance(obj, h5py.Dataset) else None)
    return names


def build_seeds(folder: Path) -> list[Seed]:
    """Small valid files, each a different layout the loader must accept."""
    import topocoll as tc

    folder.mkdir(parents=True, exist_ok=True)
    states: dict[str, Any] = {
        "sheet3d": tc.sheet(2, 1),
        "tube": tc.TubeScene(6, 1).complex,
        "fields3d": tc.sheet(1, 1),
        "grid2d": tc.grid(2, 2),
        "fields2d": tc.grid(2, 1),
        "ring2d": tc.ring(4),
        "ico2d": tc.icosahedron(),
        "line1d": tc.line(4),
    }
    _every_field_type(states["fields3d"])
    _every_field_type(states["fields2d"])
    seeds = []
    for name, c in states.items():
        path = folder / f"{name}.h5"
        tc.save(c, path)
        seeds.append(Seed(name, path, "state", c.dimension))
    seeds.append(Seed("v1fields2d", _as_version_1(folder / "fields2d.h5", folder / "v1fields2d.h5"), "state", 2))
    for name, c in {"cube": tc.cube_surface(), "ico": tc.icosahedron()}.items():
        for suffix, text in ((".obj", _obj_text(c)), (".off", _off_text(c))):
            path = folder / f"{name}{suffix}"
            path.write_text(text)
            seeds.append(Seed(f"{name}{suffix}", path, "text", 2))
    return seeds


# -- the worker (a child process: one load per request) ---------------------------------


def _exercise(c: Any, scratch: Path) -> str:
    """Uses everything a loaded complex has; returns what failed, or ""."""
    import numpy as np
    import topocoll as tc

    if not c.is_valid():
        return "is_valid() is false: " + c.validation_report()
    for d in range(c.dimension + 1):
        for name in c.fields(d):
            np.asarray(c.field(d, name)).sum()
            c.present(d, name)
        if d >= 1:
            c.csr("faces", d)
    _ = c.symbols, c.record_types, c.counts, c.points()
    tc.save(c, scratch / "round_trip.h5")
    back = tc.load(scratch / "round_trip.h5")
    if back.counts != c.counts or not back.is_valid():
        return "the round trip through save changed the complex"
    return ""


def _read(reader: str, path: str) -> Any:
    import topocoll as tc

    if reader == "load":
        return tc.load(path)
    if reader == "read_mesh":
        return tc.read_mesh(path)
    return tc.io.read_mesh_text(path)


def _answer(reader: str, path: str, scratch: Path) -> dict[str, Any]:
    try:
        c = _read(reader, path)
    except ALLOWED[reader] as e:
        return {"outcome": "raised", "type": type(e).__name__, "message": str(e)}
    except (Exception, SystemExit) as e:  # noqa: BLE001 - every other exception is counted
        return {"outcome": "exception", "type": type(e).__name__, "message": str(e), "trace": traceback.format_exc()}
    try:
        problem = _exercise(c, scratch)
    except Exception as e:  # noqa: BLE001
        problem = f"{type(e).__name__}: {e}"
    if problem:
        return {"outcome": "invalid", "message": problem}
    return {"outcome": "loaded", "counts": list(c.counts)}


def worker_main() -> None:
    """Reads `reader<TAB>path` lines, answers one JSON line each on the protocol fd."""
    protocol = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)  # anything the libraries print goes to stderr, not into the protocol
    import faulthandler

    import topocoll  # noqa: F401 - imported once, before the first request is timed

    faulthandler.enable()  # a crash leaves its Python stack in the worker's stderr

    scratch = Path(tempfile.mkdtemp(prefix="fuzz_worker_"))
    try:
        for line in sys.stdin:
            reader, path = line.rstrip("\n").split("\t", 1)
            protocol.write(json.dumps(_answer(reader, path, scratch)) + "\n")
            protocol.flush()
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def _limit_memory(gigabytes: float) -> None:
    # A huge allocation then fails as MemoryError (counted) instead of swapping the machine.
    if gigabytes > 0:
        limit = int(gigabytes * 2**30)
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))


class Worker:
    """The child process that loads; restarted after a crash or a hang."""

    def __init__(self, timeout: float, memory_gb: float, stderr_path: Path):
        self.timeout, self.memory_gb, self.stderr_path = timeout, memory_gb, stderr_path
        self.proc: subprocess.Popen[bytes] | None = None
        self.buffer = b""
        self.restarts = 0

    def _start(self) -> None:
        self.stderr = open(self.stderr_path, "wb")  # noqa: SIM115 - kept open for the child's life
        self.proc = subprocess.Popen(
            [sys.executable, __file__, "--worker"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self.stderr,
            preexec_fn=lambda: _limit_memory(self.memory_gb),
        )
        self.buffer = b""

    def stop(self) -> None:
        if self.proc is not None:
            self.proc.kill()
            self.proc.wait()
            self.stderr.close()
            self.proc = None

    def load(self, reader: str, path: Path) -> dict[str, Any]:
        if self.proc is None:
            self._start()
        assert self.proc is not None and self.proc.stdin is not None and self.proc.stdout is not None
        try:
            self.proc.stdin.write(f"{reader}\t{path}\n".encode())
            self.proc.stdin.flush()
        except BrokenPipeError:
            return self._died()
        deadline = time.monotonic() + self.timeout
        fd = self.proc.stdout.fileno()
        while b"\n" not in self.buffer:
            left = deadline - time.monotonic()
            if left <= 0:
                self.stop()
                self.restarts += 1
                return {"outcome": "hang", "message": f"no answer in {self.timeout} s"}
            ready, _, _ = select.select([fd], [], [], left)
            if ready:
                chunk = os.read(fd, 65536)
                if not chunk:
                    return self._died()
                self.buffer += chunk
        line, self.buffer = self.buffer.split(b"\n", 1)
        return dict(json.loads(line))

    def _died(self) -> dict[str, Any]:
        assert self.proc is not None
        code = self.proc.wait()
        self.stderr.close()
        self.proc = None
        self.restarts += 1
        tail = self.stderr_path.read_bytes()[-4000:].decode(errors="replace")
        return {"outcome": "crash", "message": f"worker exit status {code}", "stderr": tail}


# -- judging --------------------------------------------------------------------------


def named_place(reader: str, message: str, path: Path) -> str | None:
    """The place the message names (a dataset, attribute or line), or None."""
    p = re.escape(str(path))
    if reader == "load":
        # IoError of the loader: "'FILE': /where: what"; a file libhdf5 cannot open at
        # all names only the file, which is then the place.
        m = re.search(rf"'{p}': (/[^:]*):", message)
        if m:
            return m.group(1)
        if re.search(rf"cannot open '{p}'", message):
            return "file"
        return None
    # Mesh readers: "FILE:LINE: what" (the engine's reader) or "FILE: what" (meshio's).
    m = re.search(rf"{p}:(\d+):", message)
    if m:
        return f"line {m.group(1)}"
    return "file" if str(path) in message else None


def judge(reader: str, answer: dict[str, Any], path: Path) -> tuple[str, str | None]:
    """The outcome class, and the place the error names."""
    if answer["outcome"] != "raised":
        return answer["outcome"], None
    place = named_place(reader, answer["message"], path)
    return ("refused" if place else "unclear"), place


# -- generating -----------------------------------------------------------------------


def mutation_classes(seed: Seed) -> list[str]:
    import fuzz_mutations as fm

    if seed.reader_kind == "text":
        return sorted(fm.TEXT_MUTATIONS)
    classes = sorted(fm.BYTE_MUTATIONS) + sorted(fm.STRUCTURAL_MUTATIONS) + ["structural+bitflip"]
    return [
        c
        for c in classes
        if seed.dimension >= fm.NEEDS_DIMENSION.get(c, (0, 3))[0]
        and seed.dimension <= fm.NEEDS_DIMENSION.get(c, (0, 3))[1]
    ]


def readers_of(seed: Seed) -> list[str]:
    return ["load"] if seed.reader_kind == "state" else ["read_mesh_text", "read_mesh"]


def make_case(seeds: list[Seed], run_seed: int, i: int, out_dir: Path) -> tuple[Seed, str, str, Path]:
    """File i of a run: the same (seed, i) always gives the same file."""
    import fuzz_mutations as fm

    rng = random.Random(f"{run_seed}:{i}")
    seed = rng.choice(seeds)
    kind = rng.choice(mutation_classes(seed))
    out = out_dir / f"{i:06d}-{seed.name.replace('.', '_')}-{kind.replace('+', '_')}{seed.path.suffix}"
    try:
        if seed.reader_kind == "state":
            detail = fm.mutate_state(kind, rng, seed.path, out)
        else:
            detail = fm.mutate_text(kind, rng, seed.path, out)
    except Exception as e:  # noqa: BLE001 - a mutation that does not apply to this seed
        detail = f"mutation not applicable ({type(e).__name__}: {e}); seed copied"
        shutil.copyfile(seed.path, out)
    return seed, kind, detail, out


@dataclass
class Tally:
    by_class: dict[str, Counter[str]]
    unclear: list[str]
    bugs: list[str]

    @staticmethod
    def new() -> Tally:
        return Tally(defaultdict(Counter), [], [])


def record(tally: Tally, kind: str, reader: str, outcome: str, note: str) -> None:
    tally.by_class[f"{kind} [{reader}]"][outcome] += 1
    if outcome == "unclear":
        tally.unclear.append(note)
    if outcome in BUGS:
        tally.bugs.append(note)


def print_table(tally: Tally, files: int, seconds: float, restarts: int) -> None:
    width = max([len(k) for k in tally.by_class] + [10])
    print(f"{'mutation [reader]':<{width}} " + " ".join(f"{o:>9}" for o in OUTCOMES))
    total: Counter[str] = Counter()
    for kind in sorted(tally.by_class):
        row = tally.by_class[kind]
        total.update(row)
        print(f"{kind:<{width}} " + " ".join(f"{row[o]:>9}" for o in OUTCOMES))
    print(f"{'total':<{width}} " + " ".join(f"{total[o]:>9}" for o in OUTCOMES))
    loads = sum(total.values())
    print(
        f"\n{files} files, {loads} loads in {seconds:.1f} s ({loads / max(seconds, 1e-9):.0f} loads/s); "
        f"worker restarts: {restarts}; bugs: {sum(total[o] for o in BUGS)}"
    )
    if tally.unclear:
        print(f"\nerrors that do not name the place ({len(tally.unclear)}), first 20:")
        for note in tally.unclear[:20]:
            print("  " + note)
    if tally.bugs:
        print("\nbugs, first 30:")
        for note in tally.bugs[:30]:
            print("  " + note)


def fuzz(a: argparse.Namespace) -> int:
    work = Path(tempfile.mkdtemp(prefix="fuzz_files_"))
    keep = Path(a.keep) if a.keep else None
    if keep:
        keep.mkdir(parents=True, exist_ok=True)
    seeds = build_seeds(work / "seeds")
    worker = Worker(a.timeout, a.memory_gb, work / "worker.stderr")
    tally = Tally.new()
    start = time.monotonic()
    files = 0
    log = open(a.log, "w") if a.log else None  # noqa: SIM115 - closed below
    try:
        for i in range(a.count):
            if a.seconds and time.monotonic() - start > a.seconds:
                break
            seed, kind, detail, path = make_case(seeds, a.seed, i, work)
            files += 1
            buggy = False
            for reader in readers_of(seed):
                answer = worker.load(reader, path)
                outcome, _ = judge(reader, answer, path)
                note = (
                    f"{path.name} [{reader}] {outcome}: {detail}: {answer.get('type', '')} {answer.get('message', '')}"
                )
                record(tally, kind, reader, outcome, note[:400])
                if log:
                    log.write(
                        json.dumps(
                            {
                                "file": path.name,
                                "reader": reader,
                                "mutation": kind,
                                "detail": detail,
                                "outcome": outcome,
                                **answer,
                            }
                        )
                        + "\n"
                    )
                if outcome in BUGS:
                    buggy = True
                    if keep and answer.get("stderr"):
                        (keep / f"{path.name}.{reader}.stderr").write_text(answer["stderr"])
            if buggy and keep:
                shutil.copyfile(path, keep / path.name)
            path.unlink()
    finally:
        worker.stop()
        shutil.rmtree(work, ignore_errors=True)
        if log:
            log.close()
    print(f"fuzz_files: --seed {a.seed}; rerun one file with --count past it and --keep")
    print_table(tally, files, time.monotonic() - start, worker.restarts)
    return 1 if tally.bugs else 0


# -- the regression corpus --------------------------------------------------------------


def write_corpus(a: argparse.Namespace) -> int:
    """A few hundred mutated files, spread over the mutation classes, with the outcome
    each has now; any bug outcome stops it (the corpus records fixed behaviour)."""
    out = Path(a.write_corpus)
    out.mkdir(parents=True, exist_ok=True)
    for old in out.iterdir():
        old.unlink()
    work = Path(tempfile.mkdtemp(prefix="fuzz_corpus_"))
    seeds = build_seeds(work / "seeds")
    worker = Worker(a.timeout, a.memory_gb, work / "worker.stderr")
    entries: list[dict[str, Any]] = []
    seen: Counter[str] = Counter()
    classes = {kind for seed in seeds for kind in mutation_classes(seed)}
    per_class = -(-a.corpus_size // len(classes))
    try:
        i = 0
        while len(entries) < a.corpus_size and i < 100 * a.corpus_size:
            seed, kind, detail, path = make_case(seeds, a.seed, i, work)
            i += 1
            # Spread over classes; seeds small, so that the corpus stays small.
            if seen[kind] >= per_class or path.stat().st_size > 20_000:
                path.unlink()
                continue
            entry = _corpus_entry(worker, seed, kind, detail, path)
            if entry is None:
                print(f"write-corpus: {path.name} has a bug outcome; fix it first", file=sys.stderr)
                return 1
            seen[kind] += 1
            shutil.move(str(path), out / path.name)
            entries.append(entry)
    finally:
        worker.stop()
        shutil.rmtree(work, ignore_errors=True)
    (out / "manifest.json").write_text(json.dumps(entries, indent=1) + "\n")
    size = sum(p.stat().st_size for p in out.iterdir())
    print(f"write-corpus: {len(entries)} files, {size / 1e6:.2f} MB in {out}")
    return 0


def _corpus_entry(worker: Worker, seed: Seed, kind: str, detail: str, path: Path) -> dict[str, Any] | None:
    expect: dict[str, Any] = {}
    for reader in readers_of(seed):
        answer = worker.load(reader, path)
        outcome, place = judge(reader, answer, path)
        if outcome in BUGS:
            return None
        if outcome == "loaded":
            expect[reader] = {"outcome": "loaded", "counts": answer["counts"]}
        else:
            expect[reader] = {"outcome": "refused", "error": answer["type"], "names": place}
    return {"file": path.name, "seed": seed.name, "mutation": kind, "detail": detail, "expect": expect}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--count", type=int, default=10000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--seconds", type=float, default=0, help="stop after this long (0: no limit)")
    ap.add_argument("--keep", help="keep the files of bug outcomes here")
    ap.add_argument("--timeout", type=float, default=20.0, help="seconds per load before it counts as a hang")
    ap.add_argument("--memory-gb", type=float, default=4.0, help="the worker's address-space limit (0: none)")
    ap.add_argument("--log", help="write every outcome here, one JSON line per load")
    ap.add_argument("--write-corpus", help="write a regression corpus to this folder instead of fuzzing")
    ap.add_argument("--corpus-size", type=int, default=300)
    a = ap.parse_args()
    if a.worker:
        worker_main()
        return 0
    return write_corpus(a) if a.write_corpus else fuzz(a)


if __name__ == "__main__":
    sys.exit(main())
