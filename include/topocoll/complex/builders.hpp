#pragma once
// Builders of the complexes topocoll's scenes and tests use. Each documents its
// exact cell counts; ids are numbered with x (index i) slowest, so that the cells
// at x = nx·a come last.
//
// Every builder costs O(cells + darts) time and memory (the incidence, then
// Complex::from_incidence), except where its comment says more.
//
// Diagonal fibers (the face-diagonal springs of the Odell/Nagpal cells) are not
// cells: they are implied by the quadrilateral 2-cells, two per quad (see fibers.hpp).
#include <span>

#include "topocoll/complex/complex.hpp"

namespace topocoll {

/// nx x ny cube cells, one cube thick: x is the folding direction, y the tube axis,
/// z the thickness (z = 0 basal, z = a apical). Vertex (i,j,k) sits at (i a, j a, k a).
/// Counts: V = 2(nx+1)(ny+1), E = 2nx(ny+1) + 2(nx+1)ny + (nx+1)(ny+1),
/// F = 2nx ny + nx(ny+1) + (nx+1)ny, C = nx ny; 2F diagonal fibers.
/// 20x2: 126, 267, 182, 40 and 364 diagonals.
Complex sheet(CellId nx, CellId ny, double a = 1.0);

/// The incidence and vertex positions of sheet(nx, ny, a), for benchmarks and
/// for geometries of one's own (positions: 3 per vertex).
IncidenceData sheet_incidence(CellId nx, CellId ny);
std::vector<double> sheet_positions(CellId nx, CellId ny, double a);

/// The target of the fold: the position of sheet vertex (i, j, k) when the nx cells
/// close exactly into a ring: theta = 2 pi / nx, R = nx a / (2 pi), r_k = R - k a,
/// p = (r_k sin(i theta), j a, R - r_k cos(i theta)). (2D: drop the y coordinate.)
std::array<double, 3> wedge_position(CellId i, CellId j, int k, CellId nx, double a);

/// The sheet already closed into a tube: sheet(n, ny) in the wedge geometry with its
/// two end faces (x = 0 and x = n a) sewn. n >= 3.
/// Counts: V = 2n(ny+1), E = 2n(ny+1) + 2n ny + n(ny+1), F = 2n ny + n(ny+1) + n ny,
/// C = n ny. Betti numbers (1, 1, 0, 0). Cost: the sheet, then one batch of ny sews
/// (O(size of the complex) once).
Complex closed_ring_of_cubes(CellId n, CellId ny, double a = 1.0);

/// nx x ny squares in the plane (fields px, py): V = (nx+1)(ny+1),
/// E = nx(ny+1) + (nx+1)ny, F = nx ny. Betti numbers (1, 0, 0).
Complex grid(CellId nx, CellId ny, double a = 1.0);

/// The Odell ring of the paper's Fig. 4: grid(n, 1) bent into the 2D wedge geometry
/// (basal side y = 0 outside, apical inside) and closed by sewing its end edges.
/// n >= 3. V = 2n, E = 3n, F = n; Betti numbers (1, 1, 0). Cost: the grid, then
/// one sew.
Complex ring(CellId n, double a = 1.0);

/// A sequence of n vertices as a 1-complex (field px = i a): V = n, E = n - 1.
Complex line(CellId n, double a = 1.0);

/// The regular icosahedron's surface, a closed 2-complex of triangles with its 12
/// vertices on the unit sphere: V = 12, E = 30, F = 20; Betti numbers (1, 0, 1).
Complex icosahedron();

/// The surface of the cube [0, a]^3, a closed 2-complex of quads: V = 8, E = 12,
/// F = 6; Betti numbers (1, 0, 1).
Complex cube_surface(double a = 1.0);

/// One triangle (0, 0), (a, 0), (a/2, a sqrt(3)/2): V = E = 3, F = 1.
Complex triangle(double a = 1.0);

/// Cell shapes accepted by from_arrays.
enum class CellShape { triangle = 3, quad = 4, hexahedron = 8 };

/// A complex from a mesh: `points` is n x point_dim (1..3) row-major; `cells` is
/// m x k vertex ids (k = 3 triangles, 4 quads: a 2-complex; k = 8 hexahedra in VTK
/// order: a 3-complex). Shared edges and faces are found by their vertices. Cells
/// are reoriented consistently; a non-orientable or non-manifold mesh is a
/// TopologyError naming the cell. Cost: O(m k) expected (shared edges and faces
/// are found through hash maps keyed by their sorted vertices), then the build.
Complex from_arrays(std::span<const double> points, int point_dim, std::span<const CellId> cells,
                    CellShape shape);

/// A 2-complex from polygons of any sizes (>= 3): polygon p is
/// vertices[offsets[p] .. offsets[p+1]).
Complex from_polygons(std::span<const double> points, int point_dim, std::span<const std::int64_t> offsets,
                      std::span<const CellId> vertices);

}  // namespace topocoll
