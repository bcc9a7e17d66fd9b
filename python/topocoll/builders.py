"""Builders of the complexes the scenes and tests use. Counts are exact and documented."""

from __future__ import annotations

import numpy as np

from . import _core
from .complex import Complex


def sheet(nx: int, ny: int, a: float = 1.0) -> Complex:
    """``nx x ny`` cube cells one cube thick: x folds, y is the tube axis, z the thickness.

    Vertex (i, j, k) sits at ``(i a, j a, k a)``; z = 0 is basal, z = a apical.
    Counts: V = 2(nx+1)(ny+1), E = 2 nx(ny+1) + 2(nx+1)ny + (nx+1)(ny+1),
    F = 2 nx ny + nx(ny+1) + (nx+1)ny, C = nx ny, and 2F face-diagonal fibers.
    For 20 x 2: (126, 267, 182, 40) and 364 diagonals.
    """
    return Complex(_core.sheet(nx, ny, a))


def closed_ring_of_cubes(n: int, ny: int, a: float = 1.0) -> Complex:
    """The sheet already closed into a tube (sewn end faces), in the fold's target geometry.

    Counts for 20 x 2: (120, 260, 180, 40); Betti numbers (1, 1, 0, 0). n >= 3.
    """
    return Complex(_core.closed_ring_of_cubes(n, ny, a))


def grid(nx: int, ny: int, a: float = 1.0) -> Complex:
    """``nx x ny`` unit squares in the plane: V = (nx+1)(ny+1), E = nx(ny+1) + (nx+1)ny, F = nx ny."""
    return Complex(_core.grid(nx, ny, a))


def ring(n: int, a: float = 1.0) -> Complex:
    """The Odell ring of n square cells (2D), closed by sewing: V = 2n, E = 3n, F = n. n >= 3."""
    return Complex(_core.ring(n, a))


def line(n: int, a: float = 1.0) -> Complex:
    """A sequence of n vertices as a 1-complex (field px = i a): V = n, E = n - 1."""
    return Complex(_core.line(n, a))


def icosahedron() -> Complex:
    """The regular icosahedron's surface: a closed 2-complex of triangles, its 12
    vertices on the unit sphere (px, py, pz). V = 12, E = 30, F = 20; Betti (1, 0, 1)."""
    return Complex(_core.icosahedron())


def cube_surface(a: float = 1.0) -> Complex:
    """The surface of the cube [0, a]^3: a closed 2-complex of quads (px, py, pz).
    V = 8, E = 12, F = 6; Betti (1, 0, 1)."""
    return Complex(_core.cube_surface(a))


def triangle(a: float = 1.0) -> Complex:
    """One triangle (0, 0), (a, 0), (a/2, a sqrt(3)/2) in the plane (px, py): V = E = 3, F = 1."""
    return Complex(_core.triangle(a))


def from_arrays(points: np.ndarray, cells: np.ndarray) -> Complex:
    """A complex from a mesh.

    ``points``: float array (n, 1..3). ``cells``: int array (m, 3) triangles,
    (m, 4) quads (a 2-complex) or (m, 8) hexahedra in VTK order (a 3-complex).
    Shared edges and faces are found by their vertices; cells are reoriented
    consistently. Raises :class:`topocoll.TopologyError` for a non-manifold or
    non-orientable mesh, IndexError for a bad vertex id.
    """
    return Complex(_core.from_arrays(np.asarray(points, dtype=np.float64), _ids("cells", cells)))


def from_polygons(points: np.ndarray, offsets: np.ndarray, vertices: np.ndarray) -> Complex:
    """A 2-complex from polygons of any sizes: polygon p is ``vertices[offsets[p]:offsets[p+1]]``."""
    return Complex(
        _core.from_polygons(
            np.asarray(points, dtype=np.float64),
            _ids("offsets", offsets, ndim=1),
            _ids("vertices", vertices, ndim=1),
        )
    )


def _ids(name: str, values: object, ndim: int | None = None) -> np.ndarray:
    """Vertex ids or offsets as int64, refusing what a cast would change: a cast
    truncates 1.5 to vertex 1 and reads True as vertex 1."""
    a = np.asarray(values)
    if ndim is not None and a.ndim != ndim:
        raise ValueError(f"{name} must be a {ndim}-D array, not {a.ndim}-D (shape {a.shape})")
    if a.size == 0:
        return a.astype(np.int64)
    integral = np.issubdtype(a.dtype, np.integer) or (
        a.dtype.kind == "f" and bool(np.all(np.isfinite(a))) and bool(np.all(a == np.round(a)))
    )
    if not integral:
        raise TypeError(f"{name} must hold integers, not {a.dtype} values")
    if a.dtype != np.int64 and (a.min() < -(2**63) or a.max() >= 2**63):
        raise ValueError(f"{name}: ids beyond the int64 range")
    return a.astype(np.int64)
