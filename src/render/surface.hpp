#pragma once
// What the renderer draws of a complex, as arrays for the GL: the surface 2-cells
// fan-triangulated over shared vertices, the lines, and per-cell colours.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "topocoll/core/types.hpp"
#include "topocoll/render/renderer.hpp"

namespace topocoll {
class Complex;
}

namespace topocoll::render::detail {

/// What depends on the topology only (kept while topology_version is unchanged).
struct SurfaceTopology {
  std::vector<CellId> faces;                 ///< the surface's 2-cells
  std::vector<std::uint32_t> triangles;      ///< 3 vertex ids per triangle
  std::vector<std::uint32_t> triangle_face;  ///< per triangle: its index in faces
  std::vector<std::uint32_t> lines;          ///< 2 vertex ids per edge drawn
  std::vector<CellId> line_edges;            ///< per line: its edge
  std::vector<CellId> face_volume;           ///< 3-complex: per face, its 3-cell
};

SurfaceTopology surface_topology(const Complex& complex);

/// The vertex positions as floats (px, py, pz; pz = 0 without it), the box of the
/// finite ones, and the vertices that are not finite.
struct Positions {
  std::vector<float> xyz;
  std::array<double, 3> lo{0, 0, 0}, hi{0, 0, 0};
  bool any = false;  ///< some vertex is finite
  std::vector<CellId> bad;
};

Positions vertex_positions(const Complex& complex);

/// The surface without the cells of the vertices that are not finite (p.bad, not
/// empty: a frame without bad vertices draws the topology's arrays as they are), and
/// the warning that names them.
struct Drawn {
  SurfaceTopology kept;
  std::string warning;
};
Drawn without_bad_vertices(const Complex& complex, const SurfaceTopology& t, const Positions& p);

struct Colors {
  std::vector<Rgba> face;    ///< per surface face
  std::vector<Rgba> vertex;  ///< per vertex, when the colour field is on the vertices
  std::vector<Rgba> line;    ///< per line, when it is on the edges
};

/// The colours a style gives; ValueError for an unknown field or a bad range.
Colors surface_colors(const Complex& complex, const SurfaceTopology& t, const std::vector<CellId>& line_edges,
                      const Style& style);

}  // namespace topocoll::render::detail
