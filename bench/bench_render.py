"""Frame times of topocoll's off-screen renderer beside PyVista's (VTK) on the same
meshes, in the same run.

    python bench/bench_render.py [--sizes 20x2,316x316] [--frames 5] [--threads 1,2]

For each sheet of cubes, frame size and rasterizer thread count (llvmpipe's
LP_NUM_THREADS, fixed per process, so every configuration runs in its own process):
topocoll's median frame split into build (CPU), upload, draw, read-back and PNG
encode (zlib 1, SUB filter), and the total; PyVista's off-screen screenshot of the
same boundary quads (edges shown), median of the same number of frames after one
warm-up frame. Then the flagship movie (python -m topocoll pictures, 1280x720).
Goals: 20x2 under 30 ms per frame end to end; 1000x1000 under 1.5 s; faster than
PyVista at every size; the flagship movie under 10 s.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

TOPOCOLL = r"""
import json, statistics, sys, time, tempfile, os
import numpy as np
import topocoll as tc
nx, ny, w, h, frames = (int(x) for x in sys.argv[1:6])
t = time.perf_counter(); s = tc.sheet(nx, ny); built = time.perf_counter() - t
r = tc.Renderer((w, h), backend="osmesa")
out = np.empty((h, w, 4), np.uint8)
r.render(s, out=out)  # warm-up: the shaders' first run, the surface's first build
rows = []
path = os.path.join(tempfile.mkdtemp(), "f.png")
for _ in range(frames):
    s.field(0, "pz")[:] += 1e-9  # a new frame of the same topology, as in a movie
    t = time.perf_counter(); r.render(s, out=out); frame = time.perf_counter() - t
    t = time.perf_counter(); tc.save_png(out, path); encode = time.perf_counter() - t
    rows.append({**r.times, "encode": 1e3 * encode, "total": 1e3 * (frame + encode)})
med = {k: statistics.median(x[k] for x in rows) for k in rows[0]}
med["quads"] = len(s.boundary(2))
med["build_complex_s"] = built
print(json.dumps(med))
"""

PYVISTA = r"""
import json, statistics, sys, time
import numpy as np
import pyvista as pv
import topocoll as tc
nx, ny, w, h, frames = (int(x) for x in sys.argv[1:6])
s = tc.sheet(nx, ny)
faces = s.boundary(2)
loops = [s.vertices_of(2, int(f)) for f in faces]
cells = np.hstack([np.concatenate([[len(l)], l]) for l in loops]).astype(np.int64)
mesh = pv.PolyData(s.points(), cells)
p = pv.Plotter(off_screen=True, window_size=(w, h))
p.add_mesh(mesh, show_edges=True, color="lightgray")
p.show(auto_close=False)
first = p.screenshot(return_img=True)
times = []
for k in range(frames):
    t = time.perf_counter()
    mesh.points = mesh.points + 1e-9  # new positions, as a movie frame has (marks the mesh modified)
    p.camera.azimuth += 1.0
    p.render()  # screenshot() alone returns the last picture again
    image = p.screenshot(return_img=True)
    times.append(time.perf_counter() - t)
    assert (image != first).any(), "PyVista did not draw a new frame"
print(json.dumps({"total": 1e3 * statistics.median(times)}))
"""


def run(code: str, args: list[str], threads: int) -> dict[str, float] | None:
    env = {**os.environ, "LP_NUM_THREADS": str(threads)}
    done = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, env=env)
    if done.returncode != 0:
        print(f"  ({done.stderr.strip().splitlines()[-1] if done.stderr.strip() else 'failed'})", file=sys.stderr)
        return None
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="20x2,316x316")
    ap.add_argument("--frame-sizes", default="1280x720,1920x1080")
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--threads", default="1,2")
    a = ap.parse_args()
    try:
        import pyvista  # noqa: F401

        have_pyvista = True
    except ImportError:
        have_pyvista = False
    print("topocoll render: median ms per frame (build, upload, draw, read-back, PNG encode); PyVista same mesh")
    header = f"{'sheet':>10} {'frame':>10} {'LP':>3} {'quads':>8} {'build':>7} {'upload':>7} {'draw':>8} {'read':>6} "
    header += f"{'encode':>7} {'total':>8} {'PyVista':>8} {'ratio':>6}  goal"
    print(header)
    for size in a.sizes.split(","):
        nx, ny = size.split("x")
        for frame in a.frame_sizes.split(","):
            w, h = frame.split("x")
            for lp in (int(x) for x in a.threads.split(",")):
                args = [nx, ny, w, h, str(a.frames)]
                t = run(TOPOCOLL, args, lp)
                if t is None:
                    continue
                v = run(PYVISTA, args, lp) if have_pyvista else None
                ratio = f"{v['total'] / t['total']:6.1f}" if v else "     -"
                goal = "< 30 ms" if size == "20x2" else "< 1.5 s" if size == "1000x1000" else ""
                goal += (", " if goal else "") + "faster than PyVista"
                line = f"{size:>10} {frame:>10} {lp:>3} {t['quads']:>8} {t['build']:7.1f} {t['upload']:7.1f} "
                line += f"{t['draw']:8.1f} {t['readback']:6.1f} {t['encode']:7.1f} {t['total']:8.1f} "
                line += f"{(v['total'] if v else float('nan')):8.1f} {ratio}  {goal}"
                print(line, flush=True)
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "topocoll", "pictures", "--out", d], check=True, capture_output=True)
        print(
            f"flagship movie (python -m topocoll pictures, 1280x720, 113 frames, with the scene): "
            f"{time.perf_counter() - t:.1f} s (goal < 10 s)"
        )


if __name__ == "__main__":
    main()
