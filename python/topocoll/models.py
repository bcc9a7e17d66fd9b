"""The model library: the seed paper's transformations and patches and classic
workloads, built by the engine, ready to apply (``R.models`` in :mod:`topocoll.rules`)."""

from __future__ import annotations

from collections.abc import Sequence

from . import _core
from ._transformation import Transformation, _Built
from .complex import Complex
from .patches import Patch, Subdivision, _BuiltPatch

__all__ = ["models"]


class models:
    """The seed paper's transformations and classic workloads, ready to apply."""

    @staticmethod
    def token(n: int = 3, p: int = 2) -> Transformation:
        """``'back, 'token, 'cell => 'cell, 'back, 'token; 'back, 'token => 'token, 'back``."""
        return _Built(_core.model_token(n, p))

    @staticmethod
    def init_vertices(embedding: int = 3) -> Transformation:
        """``v => v + {m = 1.0, vx = 0.0, ..., az = 0.0}`` (the paper's init_0)."""
        return _Built(_core.model_init_vertices(embedding))

    @staticmethod
    def init_edges(embedding: int = 3) -> Transformation:
        """``e => e + {vi, vj, k, mu, L0 = |e|, vL = 0}`` with parameters k, mu."""
        return _Built(_core.model_init_edges(embedding))

    @staticmethod
    def update_spring(embedding: int = 3) -> Transformation:
        """The paper's update_spring over ``e:Edge`` (forces fx, fy[, fz] per edge)."""
        return _Built(_core.model_update_spring(embedding))

    @staticmethod
    def integration(embedding: int = 3) -> Transformation:
        """The paper's integration over ``vi:Vertex`` with a cofacesfold, physical sign."""
        return _Built(_core.model_integration(embedding))

    @staticmethod
    def game_of_life(field: str = "alive") -> Transformation:
        """Conway's Life on the 2-cells, counting the living cells that share a vertex."""
        return _Built(_core.model_game_of_life(field))

    @staticmethod
    def diffusion(n: int, p: int, field: str = "u") -> Transformation:
        """``u += rate * sum(u_nb - u)`` over the p-neighbours, parameter ``rate``."""
        return _Built(_core.model_diffusion(n, p, field))

    @staticmethod
    def declare_mechanics_records(complex: Complex, embedding: int = 3) -> None:
        """Declares the paper's record types Vertex and Edge on the complex."""
        _core.declare_mechanics_records(complex._c, embedding)

    # -- Patches ----------------------------------------------------------------------

    @staticmethod
    def surgery(
        dimension: int = 3, epsilon: float = 1e-3, corners: int = 0, ends: tuple[str, str, str] | None = None
    ) -> Patch:
        """The paper's surgery: two boundary (D-1)-cells whose vertices pair up closer
        than ``epsilon`` are merged (sewn), their values averaged by policy.

        ``f1:[dim=D-1, on the boundary, vertices (~a1..~ak)], f2:[... (~b1..~bk)],
        near(f1, f2, epsilon), |a_i - b_i| < epsilon => merge(f1, f2)``. ``corners``
        (k): 4 for the quads of a sheet of cubes, 2 for the edges of a 2D ring; 0:
        4 in 3D, 2 in 2D. ``ends=(field, first, second)`` keeps it to the boundaries
        meant to meet: f1 must carry the symbol ``first`` in the symbol field
        ``field``, f2 ``second`` (cells without the field are not candidates).
        """
        field, first, second = ends if ends is not None else ("", "", "")
        return _BuiltPatch(
            _core.model_surgery(int(dimension), float(epsilon), int(corners), str(field), str(first), str(second))
        )

    @staticmethod
    def division(flag: str = "divide") -> Patch:
        """Cell division: every hexahedral 3-cell whose bool field ``flag`` is true is
        cut in two by a new 2-cell through the midpoints of four parallel edges (new
        vertices at the midpoints; both parts get ``flag = false``). Which mid-plane
        follows the scheduler's seeded choice."""
        return _BuiltPatch(_core.model_division(flag))

    @staticmethod
    def quad_division(
        min_area: float,
        axis: str = "grows",
        rest_length: str = "L0",
        vertex_means: Sequence[str] = ("px", "py", "vx", "vy"),
    ) -> Patch:
        """Division of the quadrilateral 2-cells of a 2D tissue whose area (from
        ``px``, ``py``) exceeds ``min_area``: the two opposite edges whose bool field
        ``axis`` is true are cut at their midpoints, joined by a new edge whose
        ``rest_length`` is the mean of the cell's two other edges' (and ``axis`` false).
        New vertices take the mean of their edge's ends for each field of
        ``vertex_means``; other fields follow the split policies. In a row of Odell
        squares the cut edges are the apical and basal sides: every cell stays a quad.
        :class:`GrowthScene` divides with it."""
        return _BuiltPatch(_core.model_quad_division(float(min_area), axis, rest_length, list(vertex_means)))

    @staticmethod
    def death(dimension: int, flag: str = "dead") -> Patch:
        """Cell death: every ``dimension``-cell whose bool field ``flag`` is true is
        removed, with its faces that no other cell needs."""
        return _BuiltPatch(_core.model_death(int(dimension), flag))

    @staticmethod
    def collapse(flag: str = "collapse") -> Patch:
        """Edge collapse: every edge whose bool field ``flag`` is true is contracted,
        its two vertices merging into one (values by the fields' merge policies)."""
        return _BuiltPatch(_core.model_collapse(flag))

    @staticmethod
    def loop_subdivision() -> Subdivision:
        """Loop subdivision of a closed triangle surface (px, py, pz): every triangle
        into 4; per level V -> V + E, E -> 2E + 3F, F -> 4F."""
        return Subdivision(_core.model_loop_subdivision())

    @staticmethod
    def catmull_clark() -> Subdivision:
        """Catmull-Clark subdivision of a closed quad surface (px, py, pz): every quad
        into 4 around its face point; per level V -> V + E + F, E -> 2E + 4F, F -> 4F."""
        return Subdivision(_core.model_catmull_clark())

    @staticmethod
    def sierpinski(embedding: int = 2) -> Subdivision:
        """The Sierpinski triangle: every triangle into its three corner triangles
        (the middle one removed); positions px, py (embedding 2) or px, py, pz."""
        return Subdivision(_core.model_sierpinski(int(embedding)))

    @staticmethod
    def refine(complex: Complex, scheme: Subdivision, levels: int = 1, threads: int = 0) -> None:
        """Applies ``levels`` levels of a subdivision scheme (maximal-parallel, each
        patch once per level) in place; releases the GIL. Declares the scheme's
        record types and the bool vertex field ``edge_point`` (true on the vertices
        the last level made)."""
        if not isinstance(scheme, Subdivision):
            raise TypeError(
                "models.refine takes a scheme from models.loop_subdivision(), catmull_clark() or sierpinski()"
            )
        scheme.refine(complex, levels, threads)
