"""Off-screen pictures and movies of complexes.

:func:`render` draws a complex into an ``(H, W, 4)`` uint8 array (RGBA, top row
first) with OSMesa or EGL, headless; :class:`Renderer` keeps its GL context and
buffers across frames; :func:`save_png` writes frames fast; :class:`Movie` pipes
frames to ffmpeg (from ``imageio-ffmpeg`` or the system's). The id buffer
(:meth:`Renderer.ids`, :meth:`Renderer.pick`) tells which 2-cell each pixel shows.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _core
from ._core import RenderError
from .complex import Complex

__all__ = ["Camera", "Movie", "RenderError", "Renderer", "colormaps", "load_png", "render", "save_png"]

Color = Sequence[int]
Vec3 = Sequence[float]


class Camera:
    """Where a frame looks from.

    With ``position`` unset the camera looks at the complex's centre (or ``target``)
    from ``direction`` and stands where the whole complex is in the frame.
    ``projection`` is ``"perspective"`` or ``"orthographic"``; an orthographic frame
    shows ``distance * tan(fov / 2)`` above and below the target.
    """

    def __init__(
        self,
        position: Vec3 | None = None,
        target: Vec3 | None = None,
        up: Vec3 = (0.0, 0.0, 1.0),
        fov: float = 30.0,
        projection: str = "perspective",
        direction: Vec3 = (1.0, -1.6, 1.2),
    ) -> None:
        c = _core.Camera()
        c.projection = projection
        c.position = None if position is None else _vec3(position, "position")
        c.target = None if target is None else _vec3(target, "target")
        c.up = _vec3(up, "up")
        c.direction = _vec3(direction, "direction")
        c.fov_degrees = float(fov)
        self._c = c

    @classmethod
    def _wrap(cls, core: _core.Camera) -> Camera:
        cam = cls.__new__(cls)
        cam._c = core
        return cam

    def orbit(self, azimuth: float, elevation: float = 0.0) -> Camera:
        """This camera turned about its target by ``azimuth`` degrees around ``up``,
        then ``elevation`` degrees towards it (a new Camera)."""
        return Camera._wrap(self._c.orbited(float(azimuth), float(elevation)))

    @property
    def position(self) -> tuple[float, float, float] | None:
        p = self._c.position
        return None if p is None else (p[0], p[1], p[2])

    @property
    def target(self) -> tuple[float, float, float] | None:
        t = self._c.target
        return None if t is None else (t[0], t[1], t[2])

    def __repr__(self) -> str:
        return f"Camera(position={self.position}, target={self.target}, fov={self._c.fov_degrees})"


def _vec3(v: Vec3, what: str) -> list[float]:
    a = [float(x) for x in v]
    if len(a) != 3:
        raise ValueError(f"camera {what}: 3 coordinates, not {len(a)}")
    return a


def _color(c: Color, what: str) -> list[int]:
    a = [int(x) for x in c]
    if len(a) == 3:
        a.append(255)
    if len(a) != 4 or not all(0 <= x <= 255 for x in a):
        raise ValueError(f"{what}: an RGB or RGBA colour of 0..255 values, not {tuple(c)}")
    return a


def _size(size: Sequence[int]) -> tuple[int, int]:
    w, h = (int(x) for x in size)
    if not (1 <= w <= 16384 and 1 <= h <= 16384):
        raise ValueError(f"size {w} x {h}: each from 1 to 16384")
    return w, h


class Renderer:
    """An off-screen renderer: one GL context, reused for every frame.

    ``backend`` is ``"auto"`` (OSMesa, else EGL), ``"osmesa"`` or ``"egl"``; a process
    keeps to one. ``rasterizer_threads`` (llvmpipe's ``LP_NUM_THREADS``, fixed by the
    first context of the process) does not change the pixels, only the speed.
    """

    def __init__(self, size: Sequence[int] = (1280, 720), backend: str = "auto", rasterizer_threads: int = 0):
        self.size = _size(size)
        self._r = _core.Renderer(backend, int(rasterizer_threads))

    @property
    def backend(self) -> str:
        return self._r.backend

    @property
    def description(self) -> str:
        """The GL version and renderer, e.g. ``4.5 (Core Profile) Mesa 22.3.6, llvmpipe (...)``."""
        return self._r.description

    @property
    def last_camera(self) -> Camera:
        """The camera of the last frame, with the fitted position made explicit."""
        return Camera._wrap(self._r.last_camera)

    @property
    def times(self) -> dict[str, float]:
        """Milliseconds of the last frame: ``build``, ``upload``, ``draw``, ``readback``."""
        return dict(self._r.last_times)

    def render(
        self,
        complex: Complex,
        color_by: str | tuple[int, str] | None = None,
        camera: Camera | None = None,
        *,
        size: Sequence[int] | None = None,
        colormap: str = "viridis",
        range: tuple[float, float] | None = None,
        edges: bool = True,
        edge_color: Color = (30, 30, 35),
        points: bool = False,
        highlight: Iterable[tuple[int, int]] | None = None,
        highlight_color: Color = (230, 70, 40),
        surface: Color = (200, 200, 205),
        background: Color = (255, 255, 255),
        out: npt.NDArray[np.uint8] | None = None,
    ) -> npt.NDArray[np.uint8]:
        """The complex drawn now: an ``(H, W, 4)`` uint8 array, RGBA, top row first.

        ``color_by`` names a field (``"strain"``, or ``(dim, "strain")`` for a given
        dimension): numbers go through ``colormap`` over ``range`` (default: their
        finite min and max), symbols by category, bools highlight where true.
        ``highlight`` lists ``(dim, id)`` cells to draw in ``highlight_color``. The
        pixels are read straight into ``out`` when given (C-contiguous, that shape).
        Vertices with non-finite positions are left out with their cells, with a
        ``RuntimeWarning`` naming them.
        """
        w, h = _size(size) if size is not None else self.size
        if out is None:
            out = np.empty((h, w, 4), dtype=np.uint8)
        style = _style(
            color_by, colormap, range, edges, edge_color, points, highlight, highlight_color, surface, background
        )
        self._r.render(_core_of(complex), style, (camera or Camera())._c, out)
        for message in self._r.warnings:
            warnings.warn(message, RuntimeWarning, stacklevel=2)
        return out

    def ids(
        self, complex: Complex, camera: Camera | None = None, *, size: Sequence[int] | None = None
    ) -> npt.NDArray[np.int64]:
        """The id buffer: an ``(H, W)`` int64 array of the 2-cell each pixel shows
        (``-1`` for the background), through the same camera as :meth:`render`."""
        w, h = _size(size) if size is not None else self.size
        out = np.empty((h, w), dtype=np.int64)
        self._r.render_ids(_core_of(complex), _core.Style(), (camera or Camera())._c, out)
        return out

    def pick(self, complex: Complex, x: int, y: int, camera: Camera | None = None) -> int:
        """The 2-cell under pixel ``(x, y)`` (x from the left, y from the top), or -1."""
        w, h = self.size
        if not (0 <= x < w and 0 <= y < h):
            raise IndexError(f"pixel ({x}, {y}) is outside the {w} x {h} frame")
        return int(self.ids(complex, camera)[y, x])


def _core_of(complex: Complex) -> _core.Complex:
    if not isinstance(complex, Complex):
        raise TypeError(f"render takes a topocoll.Complex, not {type(complex).__name__}")
    return complex._c


def _style(
    color_by: str | tuple[int, str] | None,
    colormap: str,
    range: tuple[float, float] | None,
    edges: bool,
    edge_color: Color,
    points: bool,
    highlight: Iterable[tuple[int, int]] | None,
    highlight_color: Color,
    surface: Color,
    background: Color,
) -> _core.Style:
    s = _core.Style()
    if isinstance(color_by, tuple):
        s.color_dim, s.color_by = int(color_by[0]), str(color_by[1])
    elif color_by is not None:
        s.color_by = str(color_by)
    if colormap not in _core.colormaps():
        raise ValueError(f"unknown colormap {colormap!r} ({', '.join(_core.colormaps())})")
    s.colormap = colormap
    if range is not None:
        s.range = [float(range[0]), float(range[1])]
    s.edges = bool(edges)
    s.edge_color = _color(edge_color, "edge_color")
    s.points = bool(points)
    s.highlight = [(int(d), int(i)) for d, i in (highlight or [])]
    s.highlight_color = _color(highlight_color, "highlight_color")
    s.surface = _color(surface, "surface")
    s.background = _color(background, "background")
    return s


_default: Renderer | None = None


def _shared() -> Renderer:
    global _default
    if _default is None:
        _default = Renderer()
    return _default


def render(
    complex: Complex,
    color_by: str | tuple[int, str] | None = None,
    camera: Camera | None = None,
    size: Sequence[int] = (1280, 720),
    **style: Any,
) -> npt.NDArray[np.uint8]:
    """:meth:`Renderer.render` on a renderer shared by the process (made on first use)."""
    return _shared().render(complex, color_by, camera, size=size, **style)


def save_png(image: npt.NDArray[np.uint8], path: str | os.PathLike[str], alpha: bool = False) -> None:
    """Writes an ``(H, W, 4)`` uint8 frame as a PNG (RGB unless ``alpha``), with fast
    zlib settings, under a temporary name renamed into place."""
    _core.save_png(np.ascontiguousarray(image, dtype=np.uint8), os.fspath(path), bool(alpha))


def load_png(path: str | os.PathLike[str]) -> npt.NDArray[np.uint8]:
    """A PNG as an ``(H, W, 4)`` uint8 array."""
    return _core.load_png(os.fspath(path))


def colormaps() -> list[str]:
    return list(_core.colormaps())


def png_bytes(image: npt.NDArray[np.uint8]) -> bytes:
    """A frame encoded as PNG bytes (for Jupyter's ``_repr_png_``)."""
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "frame.png"
        save_png(image, path)
        return path.read_bytes()


def _ffmpeg() -> str:
    try:
        import imageio_ffmpeg

        return str(imageio_ffmpeg.get_ffmpeg_exe())
    except (ImportError, RuntimeError):
        found = shutil.which("ffmpeg")
        if found:
            return found
    raise RenderError("a movie needs ffmpeg: pip install 'topocoll[render]' (imageio-ffmpeg) or apt-get install ffmpeg")


class Movie:
    """A movie written frame by frame: raw RGBA frames piped to ffmpeg.

    ``path`` ends in ``.mp4`` (H.264, yuv420p) or ``.gif``. Frames must all have the
    size of the first (even sizes for mp4). The file is written under a temporary
    name and renamed by :meth:`close` (or the ``with`` block); a movie that fails or
    is abandoned leaves no file. ``add`` takes a frame array, or a complex and the
    arguments of :meth:`Renderer.render`.
    """

    def __init__(self, path: str | os.PathLike[str], fps: float = 30, renderer: Renderer | None = None):
        self.path = Path(path)
        if self.path.suffix.lower() not in (".mp4", ".gif"):
            raise ValueError(f"{self.path}: a movie is a .mp4 or a .gif")
        if not fps > 0:
            raise ValueError(f"fps = {fps} must be > 0")
        self.fps = float(fps)
        self.frames = 0
        self._renderer = renderer
        self._temporary = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp{self.path.suffix}")
        self._process: subprocess.Popen[bytes] | None = None
        self._size: tuple[int, int] | None = None

    def _start(self, w: int, h: int) -> None:
        codec = (
            ["-c:v", "libx264", "-pix_fmt", "yuv420p", "-preset", "veryfast", "-crf", "20"]
            if self.path.suffix.lower() == ".mp4"
            else ["-filter_complex", "[0:v]split[a][b];[a]palettegen[p];[b][p]paletteuse"]
        )
        if self.path.suffix.lower() == ".mp4" and (w % 2 or h % 2):
            raise ValueError(f"an mp4 frame needs even sizes, not {w} x {h}")
        command = [_ffmpeg(), "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgba"]
        command += ["-s", f"{w}x{h}", "-r", f"{self.fps}", "-i", "-", *codec, str(self._temporary)]
        self._process = subprocess.Popen(command, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
        self._size = (w, h)

    def add(self, frame: npt.NDArray[np.uint8] | Complex, **render: Any) -> None:
        """Appends a frame: an ``(H, W, 4)`` uint8 array, or a complex to render."""
        if isinstance(frame, Complex):
            if self._renderer is None:
                self._renderer = _shared()
            frame = self._renderer.render(frame, **render)
        image = np.ascontiguousarray(frame, dtype=np.uint8)
        if image.ndim != 3 or image.shape[2] != 4:
            raise ValueError(f"a movie frame is an (H, W, 4) uint8 array, not shape {image.shape}")
        h, w = image.shape[:2]
        if self._process is None:
            self._start(w, h)
        elif self._size != (w, h):
            mw, mh = self._size or (0, 0)
            raise ValueError(f"frame {self.frames}: {w} x {h}, the movie is {mw} x {mh}")
        assert self._process is not None and self._process.stdin is not None
        try:
            self._process.stdin.write(image.tobytes())
        except BrokenPipeError:
            self._fail()
        self.frames += 1

    def _fail(self) -> None:
        err = b""
        if self._process is not None:
            self._process.kill()
            _, err = self._process.communicate()
        self._temporary.unlink(missing_ok=True)
        self._process = None
        raise RenderError(f"{self.path}: ffmpeg failed: {err.decode(errors='replace').strip()}")

    def close(self) -> None:
        """Finishes the file and moves it into place."""
        if self._process is None:
            if self.frames == 0:
                raise ValueError(f"{self.path}: a movie needs at least one frame")
            return
        assert self._process.stdin is not None
        _, err = self._process.communicate()
        if self._process.returncode != 0:
            self._temporary.unlink(missing_ok=True)
            self._process = None
            raise RenderError(f"{self.path}: ffmpeg failed: {err.decode(errors='replace').strip()}")
        self._process = None
        os.replace(self._temporary, self.path)

    def abandon(self) -> None:
        """Stops without writing the file."""
        if self._process is not None:
            self._process.kill()
            self._process.communicate()
            self._process = None
        self._temporary.unlink(missing_ok=True)

    def __enter__(self) -> Movie:
        return self

    def __exit__(self, kind: object, *_: object) -> None:
        if kind is None:
            self.close()
        else:
            self.abandon()
