#pragma once
// Reading polygon meshes from the plain-text formats every mesh tool writes:
// Wavefront OBJ (v and f lines) and OFF. The polygons become the 2-cells of a
// complex (positions px, py, pz); points no polygon uses are dropped. Other formats
// (VTU, Gmsh, ...) load through Python's meshio (topocoll.read_mesh).
#include <filesystem>

#include "topocoll/complex/complex.hpp"

namespace topocoll {

/// A complex from an .obj or .off file, chosen by the extension. A missing file, an
/// unknown extension or a malformed line (a face naming a missing vertex, a
/// non-finite coordinate, fewer than 3 corners, a polygon description that is not a
/// valid surface) throws IoError naming the file and the line.
Complex read_mesh_text(const std::filesystem::path& path);

/// Whether read_mesh_text reads files with this path's extension.
bool is_mesh_text(const std::filesystem::path& path);

}  // namespace topocoll
