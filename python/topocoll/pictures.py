"""Pictures of runs.

``python -m topocoll pictures --out DIR`` (run by ``make demo``) runs the 20 x 2 tube
scene and writes ``tube.mp4`` (the fold coloured by spring strain, the surgery, the
token lapping the tube coloured by the token's field) and four key frames as PNGs.
``python -m topocoll movie RUN.xdmf --out run.mp4`` draws every frame of a time
series (:class:`topocoll.TimeSeriesWriter`), including those after a topology change.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from .builders import from_arrays, from_polygons
from .complex import Complex
from .render import Camera, Movie, Renderer, save_png
from .scene import TubeScene

KEY_FRAMES = ("flat_sheet", "before_surgery", "after_surgery", "token_half_way")


def spring_strain(c: Complex) -> None:
    """Face field ``strain``: the mean over a face's edges of length / L0_target - 1,
    how far the springs are from the lengths the fold drives them to."""
    p = c.points()
    _, ends = c.csr("faces", 1)
    ab = ends.reshape(-1, 2)
    length = np.linalg.norm(p[ab[:, 0]] - p[ab[:, 1]], axis=1)
    strain = length / c.field(1, "L0_target") - 1.0
    offsets, edges = c.csr("faces", 2)
    per_face = np.add.reduceat(strain[edges], offsets[:-1]) / np.diff(offsets)
    if "strain" not in c.fields(2):
        c.add_field(2, "strain", "float64")
    c.field(2, "strain")[:] = per_face


def flagship(out: Path, size: tuple[int, int] = (1280, 720), fps: float = 30, every: int = 100) -> dict[str, Path]:
    out.mkdir(parents=True, exist_ok=True)
    scene = TubeScene(20, 2)
    c = scene.complex
    renderer = Renderer(size)
    # Looking along the sheet's width: the fold curls in the picture's plane.
    renderer.render(c, camera=Camera(direction=(0.15, -1.0, 0.35)))
    fitted = renderer.last_camera
    assert fitted.position is not None and fitted.target is not None
    offset = np.subtract(fitted.position, fitted.target)

    def camera() -> Camera:
        """The flat sheet's camera, following the centre of the complex as it curls."""
        p = c.points()
        centre = (p.min(axis=0) + p.max(axis=0)) / 2
        return Camera(position=tuple(centre + offset), target=tuple(centre))

    paths = {name: out / f"tube_{k}_{name}.png" for k, name in enumerate(KEY_FRAMES)}
    last: list[np.ndarray] = []  # the previous frame, saved as "before the surgery" when it fires
    token_moves = 0
    closed = False
    t0 = time.perf_counter()

    with Movie(out / "tube.mp4", fps=fps, renderer=renderer) as movie:

        def frame(phase: str, step: int, t: float) -> None:
            nonlocal token_moves, closed
            if phase == "token":
                token = np.flatnonzero(c.field(3, "value") == c.symbol("token"))
                image = renderer.render(c, "value", camera(), highlight=[(3, int(f)) for f in token])
                token_moves += 1
                if token_moves == 10:  # half of the 20 cells of the row
                    save_png(image, paths["token_half_way"])
            else:
                spring_strain(c)
                image = renderer.render(c, (2, "strain"), camera(), colormap="coolwarm", range=(-0.5, 0.5))
                if not last:
                    save_png(image, paths["flat_sheet"])
                if phase == "closed" and not closed:
                    save_png(last[0], paths["before_surgery"])
                    save_png(image, paths["after_surgery"])
                    closed = True
            last[:] = [image.copy()]
            movie.add(image)

        summary = scene.run(frame, every=every)
    seconds = time.perf_counter() - t0
    print(f"pictures: {movie.frames} frames in {seconds:.1f} s (closed at step {summary['closure_step']})")
    written = {"movie": out / "tube.mp4", **paths}
    for name, path in written.items():
        print(f"  {name:15s} {path}")
    return written


def _topology(group: Any, points: np.ndarray) -> Complex:
    kind = group.attrs["xdmf_type"]
    kind = kind.decode() if isinstance(kind, bytes) else str(kind)
    connectivity = np.asarray(group["connectivity"], dtype=np.int64)
    if kind in ("Hexahedron", "Quadrilateral", "Triangle"):
        return from_arrays(points, connectivity)
    if kind == "Mixed":  # 3, size, vertices..., per polygon
        offsets: list[int] = [0]
        vertices: list[int] = []
        k = 0
        while k < len(connectivity):
            size = int(connectivity[k + 1])
            vertices.extend(int(v) for v in connectivity[k + 2 : k + 2 + size])
            offsets.append(len(vertices))
            k += 2 + size
        return from_polygons(points, np.array(offsets), np.array(vertices))
    raise ValueError(f"a {kind} topology is not drawn (hexahedra, quads, triangles or polygons)")


def series_frames(path: str | Path) -> Iterator[tuple[float, Complex]]:
    """The frames of a time series (``run.xdmf`` or its ``run.h5``), in order, as
    ``(time, complex)``: the complex of a frame's topology with its positions and the
    number fields the frame holds on its vertices and top cells. Needs h5py."""
    import h5py

    h5 = Path(path).with_suffix(".h5")
    with h5py.File(h5, "r") as f:
        kind = f.attrs.get("format")
        if (kind.decode() if isinstance(kind, bytes) else kind) != "topocoll-series":
            raise OSError(f"{h5}: not a topocoll time series")
        built: dict[int, Complex] = {}
        for name in sorted(f["frames"], key=int):
            frame = f["frames"][name]
            k = int(frame.attrs["topology"])
            points = np.asarray(frame["points"], dtype=np.float64)
            if k not in built:
                built = {k: _topology(f["topologies"][str(k)], points)}
            c = built[k]
            if points.shape[0] != c.count(0):
                raise OSError(f"{h5}: frame {name} has {points.shape[0]} points for {c.count(0)} vertices")
            for axis, field in enumerate(("px", "py", "pz")):
                if field in c.fields(0):
                    c.field(0, field)[:] = points[:, axis]
            for d in (0, c.dimension):
                group = frame.get(f"fields/{d}")
                for field in group or []:
                    data = np.asarray(group[field])
                    if data.ndim != 1 or data.shape[0] != c.count(d) or data.dtype.kind not in "fiu":
                        continue
                    kind_name = "float64" if data.dtype.kind == "f" else "int64"
                    if field not in c.fields(d):
                        c.add_field(d, field, kind_name)
                    c.field(d, field)[:] = data
            yield float(frame.attrs["time"]), c


def series_movie(
    path: str | Path,
    out: str | Path,
    color_by: str | None = None,
    size: tuple[int, int] = (1280, 720),
    fps: float = 30,
) -> int:
    """Draws every frame of a time series into a movie; returns the frames drawn. The
    camera is fitted to the first frame and follows the centre of the complex."""
    renderer = Renderer(size)
    offset: np.ndarray | None = None
    with Movie(out, fps=fps, renderer=renderer) as movie:
        for _, c in series_frames(path):
            p = c.points()
            centre = (p.min(axis=0) + p.max(axis=0)) / 2 if len(p) else np.zeros(3)
            if offset is None:
                renderer.render(c, color_by)
                fitted = renderer.last_camera
                assert fitted.position is not None and fitted.target is not None
                offset = np.subtract(fitted.position, fitted.target)
            movie.add(renderer.render(c, color_by, Camera(position=tuple(centre + offset), target=tuple(centre))))
    return movie.frames


def movie_main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="topocoll movie", description="Every frame of a time series into a movie.")
    parser.add_argument("series", help="RUN.xdmf (or its RUN.h5), written by a TimeSeriesWriter")
    parser.add_argument("--out", required=True, help="the movie written: .mp4 or .gif")
    parser.add_argument("--color-by", default=None, help="a number field of the vertices or the top cells")
    parser.add_argument("--size", default="1280x720", help="frame size WxH (default: 1280x720)")
    parser.add_argument("--fps", type=float, default=30)
    a = parser.parse_args(argv)
    w, h = (int(x) for x in a.size.lower().split("x"))
    n = series_movie(a.series, a.out, a.color_by, (w, h), a.fps)
    print(f"wrote {a.out} ({n} frames)")
    return 0


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="python -m topocoll pictures", description=__doc__)
    parser.add_argument("--out", default="out", help="the directory written (default: out)")
    parser.add_argument("--size", default="1280x720", help="frame size WxH (default: 1280x720)")
    parser.add_argument("--fps", type=float, default=30)
    a = parser.parse_args(argv)
    w, h = (int(x) for x in a.size.lower().split("x"))
    flagship(Path(a.out), (w, h), a.fps)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
