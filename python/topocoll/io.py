"""Saving, loading, time series (HDF5 + XDMF) and mesh import (meshio)."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterable
from io import StringIO
from typing import Any

import numpy as np

from . import _core
from .builders import from_arrays, from_polygons
from .complex import Complex


def save(complex: Complex, path: str | os.PathLike[str]) -> None:
    """Save a whole topological collection to HDF5 (layout: docs/format.md).

    The file is written under a temporary name and renamed into place, so a
    failure never leaves a partial file. Raises OSError.
    """
    _core.save(complex._c, os.fspath(path))


def load(path: str | os.PathLike[str]) -> Complex:
    """Load a file written by :func:`save`. OSError names the file and dataset at fault."""
    return Complex(_core.load(os.fspath(path)))


class TimeSeriesWriter:
    """A trajectory in HDF5 with an XDMF sidecar for ParaView; the topology may change between frames.

    Use as a context manager::

        with tc.TimeSeriesWriter("run.h5") as series:
            series.write(c, time=0.0)

    Frames go to a hidden working copy; every ``flush_seconds`` (0: every frame,
    ``math.inf``: only at close) and on :meth:`flush` the frames written so far are
    published under the final names, both files replaced at once. A run killed at
    any moment leaves a readable series holding every frame up to the last flush
    (root attribute ``status`` ``"running"``; ``"complete"`` after :meth:`close`,
    which the ``with`` block calls also when its body raises). A flush writes the
    frames since the previous one a second time. A series whose own write failed
    keeps what it had flushed. ``fields`` lists ``(dim, name)`` to write with each
    frame (default: all the fields of the vertices and of the cells shown).
    """

    def __init__(
        self, path: str | os.PathLike[str], fields: Iterable[tuple[int, str]] = (), flush_seconds: float = 5.0
    ):
        self._w = _core.TimeSeriesWriter(os.fspath(path), list(fields), float(flush_seconds))

    def write(self, complex: Complex, time: float) -> None:
        """Append a frame at ``time`` (non-decreasing)."""
        self._w.write(complex._c, float(time))

    def flush(self) -> None:
        """Publish the frames written so far under the final names."""
        self._w.flush()

    def close(self) -> None:
        """Finish and move both files into place."""
        self._w.close()

    @property
    def flushed_frames(self) -> int:
        """Frames the file under the final name holds."""
        return self._w.flushed_frames

    @property
    def frames(self) -> int:
        return self._w.frames

    @property
    def path(self) -> str:
        return self._w.path

    @property
    def xdmf_path(self) -> str:
        return self._w.xdmf_path

    def __enter__(self) -> TimeSeriesWriter:
        return self

    def __exit__(self, kind: Any, value: Any, traceback: Any) -> None:
        # The frames written so far are complete, so they are published even when
        # the body raised (a run stopped by a NaN keeps its trajectory); a series
        # whose own write failed is discarded by close().
        if kind is None:
            self.close()
        else:
            try:
                self.close()
            except OSError:
                pass


_SURFACE = ("triangle", "quad", "polygon")


def from_meshio(mesh: Any) -> Complex:
    """A complex from a ``meshio.Mesh``.

    The highest-dimensional cell blocks define the complex: hexahedra (3D), or
    triangles, quads and polygons (2D, mixed sizes allowed); lower-dimensional
    blocks (boundary faces, lines) are ignored. Points no cell uses are dropped;
    the field ``source_point`` (int64) then maps each vertex to its meshio point.
    ``point_data`` arrays become vertex fields (float64, int64, or vec<k>), and
    ``cell_data`` of the used blocks top-cell fields.
    """
    points = np.asarray(mesh.points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] not in (1, 2, 3):
        raise ValueError(f"mesh points must have shape (n, 1..3), not {points.shape}")
    blocks = list(mesh.cells)
    hexes = [i for i, b in enumerate(blocks) if b.type == "hexahedron"]
    surface = [i for i, b in enumerate(blocks) if b.type in _SURFACE or b.type.startswith("polygon")]
    if hexes:
        used_blocks = hexes
        cells = np.concatenate([np.asarray(blocks[i].data, dtype=np.int64) for i in hexes])
    elif surface:
        used_blocks = surface
        polys = [np.asarray(row, dtype=np.int64) for i in surface for row in blocks[i].data]
        cells = None
    else:
        kinds = sorted({b.type for b in blocks})
        raise ValueError(f"the mesh has no hexahedron, triangle, quad or polygon cells (it has {kinds})")
    used = np.unique(cells) if cells is not None else np.unique(np.concatenate(polys))
    # numpy would read a negative id as counted from the end: a wrong id must not
    # silently name another point.
    if used.size and (used[0] < 0 or used[-1] >= points.shape[0]):
        bad = used[0] if used[0] < 0 else used[-1]
        raise IndexError(f"a cell names point {bad}, out of range (the mesh has {points.shape[0]} points)")
    compact = used.size != points.shape[0] or not np.array_equal(used, np.arange(points.shape[0]))
    renumber = np.full(points.shape[0], -1, dtype=np.int64)
    renumber[used] = np.arange(used.size)
    if cells is not None:
        complex = from_arrays(points[used], renumber[cells])
    else:
        sizes = np.array([p.size for p in polys], dtype=np.int64)
        offsets = np.concatenate([[0], np.cumsum(sizes)])
        complex = from_polygons(points[used], offsets, renumber[np.concatenate(polys)])
    if compact:
        complex.add_field(0, "source_point", "int64")[:] = used
    for name, data in getattr(mesh, "point_data", {}).items():
        _add_array_field(complex, 0, _field_name(name), np.asarray(data)[used])
    top = complex.dimension
    for name, per_block in getattr(mesh, "cell_data", {}).items():
        arrays = [np.asarray(per_block[i]) for i in used_blocks]
        _add_array_field(complex, top, _field_name(name), np.concatenate(arrays))
    return complex


def read_mesh_text(path: str | os.PathLike[str]) -> Complex:
    """Read an .obj or .off polygon mesh with the engine's own reader (what MGS ``load``
    and the CLI use; no meshio). OSError names the file and the line at fault."""
    return Complex(_core.read_mesh_text(os.fspath(path)))


def read_mesh(path: str | os.PathLike[str]) -> Complex:
    """Read any mesh file meshio reads (VTU, MSH, OBJ, ...) into a complex (see :func:`from_meshio`).

    A file meshio cannot read, or whose cells do not form a complex, raises OSError
    naming the file and what is wrong."""
    try:
        import meshio
    except ImportError as e:  # pragma: no cover - meshio is a test dependency
        raise ImportError("read_mesh needs meshio: pip install meshio") from e
    name = os.fspath(path)
    _check_off_counts(name)
    mesh = _meshio_read(meshio, name)
    try:
        return from_meshio(mesh)
    except (ValueError, IndexError, OverflowError, TypeError) as e:  # what a wrong id, size or value raises
        raise OSError(f"{name}: the cells do not form a complex: {e}") from e


def _check_off_counts(name: str) -> None:
    # meshio's OFF reader allocates what the header's counts ask before reading any
    # value (np.fromfile with count=): a count the file's bytes cannot hold (a vertex
    # takes at least 6, "0 0 0\n", a triangle 8) is refused first.
    if not name.lower().endswith(".off") or not os.path.isfile(name):
        return
    with open(name, "rb") as f:
        head = f.read(65536).decode("latin-1").splitlines()
    lines = [line.split() for line in head[1:] if line.strip() and not line.lstrip().startswith("#")]
    try:
        vertices, faces = int(lines[0][0]), int(lines[0][1])
    except (IndexError, ValueError):
        return  # meshio says what is wrong with the header
    size = os.path.getsize(name)
    if vertices < 0 or faces < 0:
        raise OSError(f"{name}: the header declares a negative count ({vertices} vertices, {faces} faces)")
    if 6 * vertices + 8 * faces > size + 1:
        raise OSError(
            f"{name}: the header declares {vertices} vertices and {faces} faces, more than its {size} bytes hold"
        )


def _meshio_read(meshio: Any, name: str) -> Any:
    # meshio prints why its reader failed and then calls sys.exit(1), and its readers
    # raise whatever their parsing hit (ValueError, IndexError, UnicodeDecodeError...):
    # a bad file must neither end the host process nor surface as a parser's internals.
    said = StringIO()
    try:
        with contextlib.redirect_stdout(said), contextlib.redirect_stderr(StringIO()):
            return meshio.read(name)
    except OSError as e:
        raise OSError(f"{name}: cannot read the mesh: {e}") from e
    except (Exception, SystemExit) as e:  # noqa: BLE001 - see above
        reason = " ".join(said.getvalue().split()) or f"{type(e).__name__}: {e}"
        raise OSError(f"{name}: meshio cannot read the mesh: {reason}") from e


def _field_name(name: str) -> str:
    cleaned = "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in str(name))
    return cleaned if cleaned and not cleaned[0].isdigit() else "f_" + cleaned


def _add_array_field(complex: Complex, dim: int, name: str, data: np.ndarray) -> None:
    if data.shape[0] != complex.count(dim):
        raise ValueError(f"field {name!r}: {data.shape[0]} values for {complex.count(dim)} cells of dimension {dim}")
    if data.ndim == 2 and data.shape[1] == 1:
        data = data[:, 0]
    if data.ndim == 1:
        kind = "int64" if np.issubdtype(data.dtype, np.integer) else "float64"
        complex.add_field(dim, name, kind)[:] = data
    elif data.ndim == 2 and 2 <= data.shape[1] <= 16:
        complex.add_field(dim, name, f"vec{data.shape[1]}")[:] = data
    else:
        raise ValueError(f"field {name!r}: arrays of shape {data.shape} have no field type")
