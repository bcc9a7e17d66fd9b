"""topocoll: topological collections and transformations.

A *topological collection* is a cellular complex (vertices, edges, faces, volumes
and their incidence, on CGAL's Linear Cell Complex) whose cells carry values, as in
the MGS language. This package is the Python API of topocoll's C++ engine::

    import topocoll as tc
    s = tc.sheet(20, 2)                 # 20 x 2 cube cells
    s.counts                            # (126, 267, 182, 40)
    px = s.field(0, "px")               # numpy view of the vertex x positions
    tube = tc.closed_ring_of_cubes(20, 2)
    tube.betti()                        # (1, 1, 0, 0)
    tc.save(tube, "tube.h5")

Transformations (rewriting values on paths of cells) and patches (rewriting the
topology: surgery, subdivision, cell death) are in :mod:`topocoll.rules`.
"""

from . import mgs, patches, rules
from ._core import CellRef, FieldTypeError, RenderError, Symbol, TopologyError, __version__
from .builders import (
    closed_ring_of_cubes,
    cube_surface,
    from_arrays,
    from_polygons,
    grid,
    icosahedron,
    line,
    ring,
    sheet,
    triangle,
)
from .complex import Cell, Complex
from .dynamics import INTEGRATORS, Mechanics
from .io import TimeSeriesWriter, from_meshio, load, read_mesh, save
from .render import Camera, Movie, Renderer, load_png, render, save_png
from .scene import FoldScene, GrowthScene, TubeScene
from .sweeps import sweep

__all__ = [
    "Camera",
    "Movie",
    "RenderError",
    "Renderer",
    "load_png",
    "render",
    "save_png",
    "Cell",
    "CellRef",
    "Complex",
    "FoldScene",
    "GrowthScene",
    "TubeScene",
    "INTEGRATORS",
    "Mechanics",
    "FieldTypeError",
    "Symbol",
    "TimeSeriesWriter",
    "TopologyError",
    "__version__",
    "closed_ring_of_cubes",
    "cube_surface",
    "from_arrays",
    "from_meshio",
    "from_polygons",
    "grid",
    "icosahedron",
    "line",
    "load",
    "mgs",
    "patches",
    "read_mesh",
    "rules",
    "ring",
    "save",
    "sheet",
    "sweep",
    "triangle",
]
