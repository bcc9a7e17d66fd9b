#pragma once
// Group-based fields: their presentations checked and built as complexes, and the
// directions of their patterns (x |north> y) as coordinate displacements.
#include <array>
#include <optional>
#include <string>

#include "lang/ast.hpp"
#include "topocoll/complex/complex.hpp"
#include "topocoll/lang/program.hpp"

namespace topocoll::lang::detail {

/// The GBF a `gbf` declaration presents; SyntaxError for a presentation topocoll
/// cannot build (naming what it can).
GbfType gbf_type(const ast::Decl& d, const Source& source);

/// G(n1, n2): n1 positions along the first generator, n2 along the second (a cyclic
/// generator takes its period). Squares of side 1, or hexagons 1 apart.
Complex build_gbf(const GbfType& g, CellId n1, CellId n2);

/// The displacement of direction `text` (a generator, -g, or g + h) in the
/// coordinates of the first two generators; nullopt if it names no generator.
std::optional<std::array<int, 2>> displacement(const GbfType& g, const std::string& text);

}  // namespace topocoll::lang::detail
