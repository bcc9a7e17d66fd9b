#include "topocoll/models/patches.hpp"

#include <cmath>

#include "models/building_blocks.hpp"

namespace topocoll::models {

using namespace rewrite;
using namespace detail;

Patch surgery(int dimension, double epsilon, int corners, const SurgeryEnds& ends) {
  TC_REQUIRE(dimension == 2 || dimension == 3, ValueError,
             "surgery: dimension = " << dimension << " (2 or 3)");
  TC_REQUIRE(std::isfinite(epsilon) && epsilon > 0, ValueError,
             "surgery: epsilon = " << epsilon << " must be > 0");
  const int k = corners > 0 ? corners : dimension == 3 ? 4 : 2;
  Patch p;
  p.name = "surgery";
  Clause f1, f2;
  f1.name = "f1";
  f2.name = "f2";
  f1.dim = f2.dim = dimension - 1;
  f1.on_boundary = f2.on_boundary = true;
  Expr close;
  for (int i = 0; i < k; ++i) {
    Clause a, b;
    a.name = "a" + std::to_string(i + 1);
    b.name = "b" + std::to_string(i + 1);
    a.dim = b.dim = 0;
    // Kept (~a1): two pairs of faces that share vertices merge in the same step.
    a.keep = b.keep = true;
    (dimension == 3 ? f1.vertices : f1.faces).push_back(a.name);
    (dimension == 3 ? f2.vertices : f2.faces).push_back(b.name);
    p.clauses.push_back(a);
    p.clauses.push_back(b);
  }
  if (!ends.field.empty()) {
    TC_REQUIRE(!ends.first.empty() && !ends.second.empty(), ValueError,
               "surgery: ends on field '" << ends.field << "' need both symbols (first, second)");
    // Clause tests read their own cells: f1 is element 0, f2 element 1.
    f1.test = eq(field(0, ends.field), symbol(ends.first));
    f2.test = eq(field(1, ends.field), symbol(ends.second));
  }
  p.clauses.insert(p.clauses.begin(), {f1, f2});
  // Element indices: f1 = 0, f2 = 1, then a1, b1, a2, b2, ...
  const char* axes[3] = {"px", "py", "pz"};
  for (int i = 0; i < k; ++i) {
    const int ai = 2 + 2 * i, bi = 3 + 2 * i;
    Expr d2;
    for (int a = 0; a < (dimension == 3 ? 3 : 2); ++a) {
      const Expr d = field(ai, axes[a]) - field(bi, axes[a]);
      d2 = a == 0 ? d * d : d2 + d * d;
    }
    const Expr ok = lt(d2, constant(epsilon * epsilon));
    close = i == 0 ? ok : all_of(close, ok);
  }
  p.predicate = close;
  p.near.push_back({"f1", "f2", epsilon});
  // The corner pairs too: checked as soon as the lists bind them, these prune the
  // rotations of f2's list that do not pair its corners with f1's (the predicate, over
  // complete matches only, decides exactly).
  for (int i = 0; i < k; ++i)
    p.near.push_back({"a" + std::to_string(i + 1), "b" + std::to_string(i + 1), epsilon});
  p.rhs.push_back(merge("f1", "f2"));
  return p;
}

Patch division(const std::string& flag) {
  TC_REQUIRE(!flag.empty(), ValueError, "division: the flag field needs a name");
  Patch p;
  p.name = "division";
  Clause c = cell_clause("c", 3, {}, false);
  c.test = field(0, flag);
  p.clauses.push_back(c);
  auto k_ = [](const char* x, int k) { return x + std::to_string(k % 4 + 1); };
  for (int k = 0; k < 4; ++k) {
    p.clauses.push_back(
        cell_clause(k_("f", k), 2, {k_("u", k), k_("w", k), k_("w", k + 1), k_("u", k + 1)}, false));
    p.incidences.push_back({k_("f", k), "c"});
  }
  for (int k = 0; k < 4; ++k)
    p.clauses.push_back(cell_clause(k_("e", k), 1, {k_("u", k), k_("w", k)}, false));
  // The corners are kept: the cells around share them.
  for (int k = 0; k < 4; ++k) p.clauses.push_back(cell_clause(k_("u", k), 0, {}, true));
  for (int k = 0; k < 4; ++k) p.clauses.push_back(cell_clause(k_("w", k), 0, {}, true));
  for (int k = 0; k < 4; ++k) {
    std::vector<std::pair<std::string, Expr>> values;
    for (const char* x : {"px", "py", "pz"})
      values.emplace_back(x, 0.5 * (field(element(p, k_("u", k)), x) + field(element(p, k_("w", k)), x)));
    p.rhs.push_back(with_values(split_edge(k_("e", k), k_("m", k)), values));
  }
  for (int k = 0; k < 4; ++k) p.rhs.push_back(split_face(k_("f", k), k_("m", k), k_("m", k + 1), k_("g", k)));
  p.rhs.push_back(split_volume("c", {"m1", "m2", "m3", "m4"}, "s", "c2"));
  p.rhs.push_back(set_values("c2", {{flag, constant(false)}}));
  p.rhs.push_back(set_values("c", {{flag, constant(false)}}));
  return p;
}

Patch quad_division(double min_area, const std::string& axis, const std::string& rest_length,
                    const std::vector<std::string>& vertex_means) {
  TC_REQUIRE(std::isfinite(min_area) && min_area > 0, ValueError,
             "quad_division: min_area = " << min_area << " must be finite and > 0");
  TC_REQUIRE(!axis.empty() && !rest_length.empty(), ValueError,
             "quad_division: the axis and rest-length fields need names");
  Patch p;
  p.name = "quad_division";
  const std::vector<std::string> u{"u1", "u2", "u3", "u4"}, e{"e1", "e2", "e3", "e4"};
  Clause c;
  c.name = "c";
  c.dim = 2;
  c.faces = e;
  c.vertices = u;
  p.clauses.push_back(c);
  for (int k = 0; k < 4; ++k) {
    Clause edge = cell_clause(e[static_cast<std::size_t>(k)], 1, {}, false);
    if (k % 2 == 0) {
      edge.test = field(static_cast<int>(p.clauses.size()), axis);
    } else {
      // The sides are only read: two neighbours dividing in one step share one.
      edge.keep = true;
    }
    p.clauses.push_back(edge);
  }
  for (const auto& x : u) p.clauses.push_back(cell_clause(x, 0, {}, true));
  auto at = [&](const std::string& name, const char* f) { return field(element(p, name), f); };
  // Twice the signed area (the shoelace formula over the loop u1 u2 u3 u4).
  Expr twice_area;
  for (int k = 0; k < 4; ++k) {
    const auto& a = u[static_cast<std::size_t>(k)];
    const auto& b = u[static_cast<std::size_t>((k + 1) % 4)];
    const Expr term = at(a, "px") * at(b, "py") - at(b, "px") * at(a, "py");
    twice_area = k == 0 ? term : twice_area + term;
  }
  p.predicate = gt(unary(Op::abs, twice_area), constant(2 * min_area));
  auto means = [&](const std::string& a, const std::string& b) {
    std::vector<std::pair<std::string, Expr>> values;
    for (const auto& f : vertex_means)
      values.emplace_back(f, 0.5 * (field(element(p, a), f) + field(element(p, b), f)));
    return values;
  };
  p.rhs.push_back(with_values(split_edge("e1", "m1"), means("u1", "u2")));
  p.rhs.push_back(with_values(split_edge("e3", "m3"), means("u3", "u4")));
  const Expr side_rest = 0.5 * (field(element(p, "e2"), rest_length) + field(element(p, "e4"), rest_length));
  p.rhs.push_back(with_values(split_face("c", "m1", "m3", "s", "c2"),
                              {{rest_length, side_rest}, {axis, constant(false)}}));
  return p;
}

Patch death(int dimension, const std::string& flag) {
  TC_REQUIRE(dimension >= 1 && dimension <= 3, ValueError, "death: dimension = " << dimension << " (1 to 3)");
  Patch p;
  p.name = "death";
  Clause c = cell_clause("c", dimension, {}, false);
  c.test = field(0, flag);
  p.clauses.push_back(c);
  p.rhs.push_back(remove_cell("c"));
  return p;
}

Patch collapse(const std::string& flag) {
  Patch p;
  p.name = "collapse";
  Clause e = cell_clause("e", 1, {"a", "b"}, false);
  e.test = field(0, flag);
  p.clauses.push_back(e);
  // The ends are part of the match: two collapses sharing a vertex conflict.
  p.clauses.push_back(cell_clause("a", 0, {}, false));
  p.clauses.push_back(cell_clause("b", 0, {}, false));
  p.rhs.push_back(contract("e"));
  return p;
}

}  // namespace topocoll::models
