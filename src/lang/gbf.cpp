#include "lang/gbf.hpp"

#include <cmath>
#include <map>
#include <vector>

#include "topocoll/complex/builders.hpp"

namespace topocoll::lang::detail {

namespace {

int generator_index(const GbfType& g, const std::string& name) {
  for (std::size_t k = 0; k < g.generators.size(); ++k)
    if (g.generators[k] == name) return static_cast<int>(k);
  return -1;
}

}  // namespace

GbfType gbf_type(const ast::Decl& d, const Source& source) {
  auto fail = [&](const std::string& message) {
    throw SyntaxError(source, d.span, "gbf " + d.name + ": " + message);
  };
  GbfType g;
  g.name = d.name;
  g.generators = d.generators;
  g.period.assign(d.generators.size(), 0);
  for (std::size_t i = 0; i < d.generators.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (d.generators[i] == d.generators[j]) fail("the generator '" + d.generators[i] + "' is listed twice");
  const std::string supported =
      " (topocoll builds <a, b> with relations n a = 0 (n >= 3), and <a, b, c; a + b = c>)";
  if (d.generators.size() == 3) {
    if (d.relations.size() != 1) fail("three generators need the one relation a + b = c" + supported);
    std::map<std::string, int> coef;
    for (const auto& [gen, k] : d.relations[0]) coef[gen] += k;
    const auto& a = d.generators;
    if (!(coef[a[0]] == coef[a[1]] && coef[a[2]] == -coef[a[0]] && std::abs(coef[a[0]]) == 1))
      fail("the relation is not " + a[0] + " + " + a[1] + " = " + a[2] + supported);
    g.hexagonal = true;
    return g;
  }
  if (d.generators.size() != 2) fail(std::to_string(d.generators.size()) + " generators" + supported);
  for (const auto& relation : d.relations) {
    std::map<std::string, int> coef;
    for (const auto& [gen, k] : relation) coef[gen] += k;
    int nonzero = 0;
    std::string which;
    int n = 0;
    for (const auto& [gen, k] : coef)
      if (k != 0) ++nonzero, which = gen, n = std::abs(k);
    if (nonzero != 1) fail("a relation between two generators" + supported);
    if (n < 3)
      fail("the period " + std::to_string(n) + " of " + which +
           " is below 3: the cells would fold onto themselves");
    g.period[static_cast<std::size_t>(generator_index(g, which))] = n;
  }
  return g;
}

std::optional<std::array<int, 2>> displacement(const GbfType& g, const std::string& text) {
  std::array<int, 2> d{0, 0};
  std::size_t at = 0;
  while (at < text.size()) {
    int sign = 1;
    if (text[at] == '+') ++at;
    if (at < text.size() && text[at] == '-') sign = -1, ++at;
    std::size_t end = text.find_first_of("+-", at);
    if (end == std::string::npos) end = text.size();
    const int k = generator_index(g, text.substr(at, end - at));
    if (k < 0) return std::nullopt;
    if (k == 2) {  // c = a + b
      d[0] += sign, d[1] += sign;
    } else {
      d[static_cast<std::size_t>(k)] += sign;
    }
    at = end;
  }
  return d;
}

Complex build_gbf(const GbfType& g, CellId n1, CellId n2) {
  if (g.period[0] > 0) n1 = g.period[0];
  if (g.period.size() > 1 && g.period[1] > 0) n2 = g.period[1];
  if (n1 < 1 || n2 < 1 || n1 > 10000 || n2 > 10000)
    throw ValueError(g.name + "(" + std::to_string(n1) + ", " + std::to_string(n2) +
                     "): sizes from 1 to 10000");
  std::vector<double> points;
  std::vector<std::int64_t> offsets{0};
  std::vector<CellId> vertices;
  std::map<std::pair<long long, long long>, CellId> seen;
  auto vertex = [&](double x, double y, long long kx, long long ky) {
    const auto [it, added] = seen.try_emplace({kx, ky}, static_cast<CellId>(points.size() / 2));
    if (added) points.insert(points.end(), {x, y});
    return it->second;
  };
  if (g.hexagonal) {
    // Centres i A + j B with A at 0 degrees and B at 120: the neighbours along a, b
    // and a + b are then three of the six edge neighbours.
    const double s3 = std::sqrt(3.0);
    for (CellId i = 0; i < n1; ++i)
      for (CellId j = 0; j < n2; ++j) {
        const double cx = static_cast<double>(i) - 0.5 * static_cast<double>(j);
        const double cy = 0.5 * s3 * static_cast<double>(j);
        for (int k = 0; k < 6; ++k) {
          const double angle = (30.0 + 60.0 * k) * std::numbers::pi / 180.0;
          const double x = cx + std::cos(angle) / s3, y = cy + std::sin(angle) / s3;
          vertices.push_back(vertex(x, y, std::llround(x * 1e6), std::llround(y * 1e6)));
        }
        offsets.push_back(static_cast<std::int64_t>(vertices.size()));
      }
  } else {
    // Square (i, j) has corners (i, j) .. (i + 1, j + 1); a cyclic generator wraps
    // its coordinate, which closes the grid into a cylinder or a torus.
    const bool wrap1 = g.period[0] > 0, wrap2 = g.period[1] > 0;
    for (CellId i = 0; i < n1; ++i)
      for (CellId j = 0; j < n2; ++j) {
        const std::array<std::pair<CellId, CellId>, 4> corners{
            {{i, j}, {i + 1, j}, {i + 1, j + 1}, {i, j + 1}}};
        for (auto [u, v] : corners) {
          const CellId ku = wrap1 ? u % n1 : u, kv = wrap2 ? v % n2 : v;
          vertices.push_back(vertex(static_cast<double>(u), static_cast<double>(v), ku, kv));
        }
        offsets.push_back(static_cast<std::int64_t>(vertices.size()));
      }
  }
  Complex c = from_polygons(points, 2, offsets, vertices);
  const std::size_t cells = static_cast<std::size_t>(n1 * n2);
  for (std::size_t k = 0; k < 2; ++k) {
    auto coordinate = c.fields(2).add(g.generators[k], FieldType::int64(), true).values<std::int64_t>();
    for (std::size_t f = 0; f < cells; ++f)
      coordinate[f] = static_cast<std::int64_t>(k == 0 ? f / static_cast<std::size_t>(n2)
                                                       : f % static_cast<std::size_t>(n2));
  }
  return c;
}

}  // namespace topocoll::lang::detail
