#pragma once
// Helpers the model catalogue shares to build its rules and clauses.
#include <string>
#include <vector>

#include "core/check.hpp"
#include "topocoll/rewrite/patch.hpp"
#include "topocoll/rewrite/transformation.hpp"

namespace topocoll::models::detail {

using namespace topocoll::rewrite;

inline const char* const axes[3] = {"x", "y", "z"};

inline void check_embedding(int embedding, const char* where) {
  TC_REQUIRE(embedding == 2 || embedding == 3, ValueError,
             where << ": embedding = " << embedding << " (2 or 3 coordinates)");
}

inline std::string coord(const char* prefix, int axis) {
  return std::string(prefix) + axes[axis];
}

inline Rule one_rule(std::string name, std::vector<Element> pattern, std::vector<Replacement> replacement) {
  Rule r;
  r.name = std::move(name);
  r.pattern = std::move(pattern);
  r.replacement = std::move(replacement);
  return r;
}

inline std::vector<std::string> coords(int embedding) {
  std::vector<std::string> out{"px", "py"};
  if (embedding == 3) out.push_back("pz");
  return out;
}

inline Clause vertex_clause(const std::string& name, bool edge_point) {
  Clause c;
  c.name = name;
  c.dim = 0;
  c.keep = true;
  // Old vertices have edge_point = false (set every level), new ones true.
  c.test = edge_point ? field(0, "edge_point") : negation(field(0, "edge_point"));
  return c;
}

inline Clause cell_clause(const std::string& name, int dim, std::vector<std::string> vertices, bool keep) {
  Clause c;
  c.name = name;
  c.dim = dim;
  c.keep = keep;
  if (dim == 1)
    c.faces = std::move(vertices);
  else
    c.vertices = std::move(vertices);
  return c;
}

/// The index of the clause called `name` (expressions name elements by index).
inline int element(const Patch& p, const std::string& name) {
  for (std::size_t k = 0; k < p.clauses.size(); ++k)
    if (p.clauses[k].name == name) return static_cast<int>(k);
  TC_FAIL(std::logic_error, "internal error: no clause " << name);
}

}  // namespace topocoll::models::detail
