"""The scenes of the golden images (scripts/golden_images.py writes them,
test_render.py compares against them)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import numpy.typing as npt
import topocoll as tc


def _sheet(r: tc.Renderer) -> npt.NDArray[np.uint8]:
    return r.render(tc.sheet(20, 2))


def _grid_scalar(r: tc.Renderer) -> npt.NDArray[np.uint8]:
    g = tc.grid(8, 6)
    g.add_field(2, "u", "float64")[:] = np.arange(g.count(2), dtype=float)
    return r.render(g, "u", tc.Camera(direction=(0.0, 0.0, 1.0), up=(0.0, 1.0, 0.0), projection="orthographic"))


def _icosahedron(r: tc.Renderer) -> npt.NDArray[np.uint8]:
    ball = tc.icosahedron()
    tc.models.models.loop_subdivision().refine(ball, 1)
    return r.render(ball, "pz", tc.Camera(direction=(1.0, 0.4, 0.3)), colormap="plasma", points=True)


def _tube_token(r: tc.Renderer) -> npt.NDArray[np.uint8]:
    t = tc.closed_ring_of_cubes(12, 2)
    x, z = t.field(0, "px"), t.field(0, "pz")
    angle, radius = 2 * np.pi * x / 12.0, 2.5 + z
    x[:], z[:] = radius * np.cos(angle), radius * np.sin(angle)
    return r.render(t, highlight=[(3, 0), (3, 1)], camera=tc.Camera(direction=(0.3, -1.0, 0.5)))


SCENES: dict[str, Callable[[tc.Renderer], npt.NDArray[np.uint8]]] = {
    "sheet": _sheet,
    "grid_scalar": _grid_scalar,
    "icosahedron": _icosahedron,
    "tube_token": _tube_token,
}
