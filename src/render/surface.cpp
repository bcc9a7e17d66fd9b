#include "render/surface.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <unordered_set>

#include "core/check.hpp"
#include "topocoll/complex/complex.hpp"
#include "topocoll/view/view.hpp"

namespace topocoll::render::detail {

namespace {

/// The first few ids of a list, for a warning.
std::string some_ids(const std::vector<CellId>& ids) {
  std::ostringstream out;
  for (std::size_t k = 0; k < ids.size() && k < 8; ++k) out << (k ? ", " : "") << ids[k];
  if (ids.size() > 8) out << ", ...";
  return out.str();
}

// Ten well-separated categorical colours (the common "tab10" set).
constexpr Rgba categories[] = {{31, 119, 180, 255},  {255, 127, 14, 255},  {44, 160, 44, 255},
                               {214, 39, 40, 255},   {148, 103, 189, 255}, {140, 86, 75, 255},
                               {227, 119, 194, 255}, {127, 127, 127, 255}, {188, 189, 34, 255},
                               {23, 190, 207, 255}};

/// Where the colour field lives: dimension and column, or none.
struct ColorField {
  int dim = -1;
  const Column* column = nullptr;
};

ColorField find_color_field(const Complex& c, const Style& s) {
  if (s.color_by.empty()) return {};
  const int D = c.dimension();
  if (s.color_dim >= 0) {
    TC_REQUIRE(s.color_dim <= D, ValueError,
               "color_by: dimension " << s.color_dim << " (the complex has dimensions 0 to " << D << ")");
    const Column* col = c.fields(s.color_dim).find(s.color_by);
    TC_REQUIRE(col, ValueError,
               "color_by: the " << s.color_dim << "-cells have no field '" << s.color_by << "'");
    return {s.color_dim, col};
  }
  for (int d = D; d >= 0; --d)
    if (const Column* col = c.fields(d).find(s.color_by)) return {d, col};
  std::ostringstream known;
  for (int d = D; d >= 0; --d)
    for (const auto& n : c.fields(d).names()) known << " " << d << ":" << n;
  TC_FAIL(ValueError, "color_by: no cells have a field '"
                          << s.color_by << "' (fields:" << (known.str().empty() ? " none" : known.str())
                          << ")");
}

/// A column's values as colours, one per row.
class Painter {
 public:
  Painter(const Column& col, const Style& s) : col_(col), s_(s) {
    const FieldKind k = col.type().kind();
    TC_REQUIRE(k != FieldKind::vector && k != FieldKind::cell, ValueError,
               "color_by: field '" << col.name() << "' is a " << col.type().name()
                                   << "; colours come from number, bool or symbol fields");
    if (k == FieldKind::float64 || k == FieldKind::int64) scalar_range();
  }

  Rgba operator()(std::size_t row) const {
    if (!col_.present(row)) return s_.missing;
    switch (col_.type().kind()) {
      case FieldKind::float64:
        return scalar(col_.values<double>()[row]);
      case FieldKind::int64:
        return scalar(static_cast<double>(col_.values<std::int64_t>()[row]));
      case FieldKind::boolean:
        return col_.values<std::uint8_t>()[row] ? s_.highlight_color : s_.surface;
      case FieldKind::symbol: {
        const std::int32_t id = col_.values<std::int32_t>()[row];
        return categories[static_cast<std::size_t>(id) % std::size(categories)];
      }
      default:
        return s_.missing;
    }
  }

 private:
  double number(std::size_t row) const {
    return col_.type().kind() == FieldKind::float64 ? col_.values<double>()[row]
                                                    : static_cast<double>(col_.values<std::int64_t>()[row]);
  }

  void scalar_range() {
    if (s_.range) {
      lo_ = (*s_.range)[0];
      hi_ = (*s_.range)[1];
      TC_REQUIRE(std::isfinite(lo_) && std::isfinite(hi_) && lo_ < hi_, ValueError,
                 "range: (" << lo_ << ", " << hi_ << ") must be finite and increasing");
      return;
    }
    bool seen = false;
    for (std::size_t r = 0; r < col_.rows(); ++r) {
      if (!col_.present(r)) continue;
      const double v = number(r);
      if (!std::isfinite(v)) continue;
      lo_ = seen ? std::min(lo_, v) : v;
      hi_ = seen ? std::max(hi_, v) : v;
      seen = true;
    }
  }

  Rgba scalar(double v) const {
    if (!std::isfinite(v)) return s_.missing;
    const double t = hi_ > lo_ ? (v - lo_) / (hi_ - lo_) : 0.5;
    return colormap(s_.colormap, std::clamp(t, 0.0, 1.0));
  }

  const Column& col_;
  const Style& s_;
  double lo_ = 0, hi_ = 1;
};

}  // namespace

SurfaceTopology surface_topology(const Complex& complex) {
  SurfaceTopology t;
  const int D = complex.dimension();
  const auto view = complex.view();
  if (D >= 2) {
    if (D == 3) {
      t.faces = complex.boundary(2);
    } else {
      t.faces.resize(static_cast<std::size_t>(complex.count(2)));
      for (std::size_t f = 0; f < t.faces.size(); ++f) t.faces[f] = static_cast<CellId>(f);
    }
    for (std::size_t k = 0; k < t.faces.size(); ++k) {
      const auto loop = view->loop_of(static_cast<std::size_t>(t.faces[k]));
      for (std::size_t i = 1; i + 1 < loop.size(); ++i) {
        t.triangles.insert(t.triangles.end(),
                           {static_cast<std::uint32_t>(loop[0]), static_cast<std::uint32_t>(loop[i]),
                            static_cast<std::uint32_t>(loop[i + 1])});
        t.triangle_face.push_back(static_cast<std::uint32_t>(k));
      }
      if (D == 3) t.face_volume.push_back(view->cofaces_of(2, static_cast<std::size_t>(t.faces[k]))[0]);
    }
  }
  // The lines: every edge of a 1- or 2-complex, the surface's edges of a 3-complex.
  std::vector<CellId> edges;
  if (D == 3) {
    std::vector<std::uint8_t> seen(static_cast<std::size_t>(complex.count(1)), 0);
    for (CellId f : t.faces)
      for (Index e : view->faces_of(2, static_cast<std::size_t>(f)))
        if (!seen[static_cast<std::size_t>(e)]++) edges.push_back(e);
    std::sort(edges.begin(), edges.end());
  } else if (D >= 1) {
    edges.resize(static_cast<std::size_t>(complex.count(1)));
    for (std::size_t e = 0; e < edges.size(); ++e) edges[e] = static_cast<CellId>(e);
  }
  for (CellId e : edges) {
    const auto ends = view->faces_of(1, static_cast<std::size_t>(e));
    if (ends.size() != 2) continue;
    t.lines.insert(t.lines.end(), {static_cast<std::uint32_t>(ends[0]), static_cast<std::uint32_t>(ends[1])});
    t.line_edges.push_back(e);
  }
  return t;
}

Positions vertex_positions(const Complex& complex) {
  Positions p;
  const auto n = static_cast<std::size_t>(complex.count(0));
  p.xyz.assign(3 * n, 0.0F);
  const char* names[3] = {"px", "py", "pz"};
  const Column* cols[3];
  for (int a = 0; a < 3; ++a) {
    cols[a] = complex.fields(0).find(names[a]);
    if (cols[a] && cols[a]->type() != FieldType::float64()) cols[a] = nullptr;
  }
  TC_REQUIRE(n == 0 || cols[0], ValueError, "render: the vertices have no position px (float64)");
  for (std::size_t v = 0; v < n; ++v) {
    double x[3] = {0, 0, 0};
    bool finite = true;
    for (int a = 0; a < 3; ++a)
      if (cols[a]) {
        x[a] = cols[a]->present(v) ? cols[a]->values<double>()[v] : std::nan("");
        finite = finite && std::isfinite(x[a]) && std::abs(x[a]) < 1e30;
      }
    if (!finite) {
      p.bad.push_back(static_cast<CellId>(v));
      continue;
    }
    for (int a = 0; a < 3; ++a) {
      p.xyz[3 * v + static_cast<std::size_t>(a)] = static_cast<float>(x[a]);
      p.lo[static_cast<std::size_t>(a)] = p.any ? std::min(p.lo[static_cast<std::size_t>(a)], x[a]) : x[a];
      p.hi[static_cast<std::size_t>(a)] = p.any ? std::max(p.hi[static_cast<std::size_t>(a)], x[a]) : x[a];
    }
    p.any = true;
  }
  return p;
}

Drawn without_bad_vertices(const Complex& complex, const SurfaceTopology& t, const Positions& p) {
  Drawn d;
  std::vector<std::uint8_t> bad(static_cast<std::size_t>(complex.count(0)), 0);
  for (CellId v : p.bad) bad[static_cast<std::size_t>(v)] = 1;
  // A face with one bad corner goes whole (all its triangles).
  std::vector<std::uint8_t> dropped(t.faces.size(), 0);
  for (std::size_t k = 0; k < t.triangle_face.size(); ++k) {
    const std::uint32_t* tri = &t.triangles[3 * k];
    if (bad[tri[0]] || bad[tri[1]] || bad[tri[2]]) dropped[t.triangle_face[k]] = 1;
  }
  std::vector<CellId> dropped_faces;
  for (std::size_t k = 0; k < t.faces.size(); ++k)
    if (dropped[k]) dropped_faces.push_back(t.faces[k]);
  for (std::size_t k = 0; k < t.triangle_face.size(); ++k) {
    if (dropped[t.triangle_face[k]]) continue;
    d.kept.triangles.insert(d.kept.triangles.end(), &t.triangles[3 * k], &t.triangles[3 * k] + 3);
    d.kept.triangle_face.push_back(t.triangle_face[k]);
  }
  for (std::size_t k = 0; k < t.line_edges.size(); ++k) {
    if (bad[t.lines[2 * k]] || bad[t.lines[2 * k + 1]]) continue;
    d.kept.lines.insert(d.kept.lines.end(), {t.lines[2 * k], t.lines[2 * k + 1]});
    d.kept.line_edges.push_back(t.line_edges[k]);
  }
  std::ostringstream w;
  w << p.bad.size() << " vertices have non-finite positions and are left out with their cells (vertices "
    << some_ids(p.bad) << "; 2-cells " << (dropped_faces.empty() ? "none" : some_ids(dropped_faces)) << ")";
  d.warning = w.str();
  return d;
}

Colors surface_colors(const Complex& complex, const SurfaceTopology& t, const std::vector<CellId>& line_edges,
                      const Style& style) {
  Colors c;
  c.face.assign(t.faces.size(), style.surface);
  const ColorField field = find_color_field(complex, style);
  if (field.column) {
    const Painter paint(*field.column, style);
    const int D = complex.dimension();
    if (field.dim == 2) {
      for (std::size_t k = 0; k < t.faces.size(); ++k)
        c.face[k] = paint(static_cast<std::size_t>(t.faces[k]));
    } else if (field.dim == 3 && D == 3) {
      for (std::size_t k = 0; k < t.faces.size(); ++k)
        c.face[k] = paint(static_cast<std::size_t>(t.face_volume[k]));
    } else if (field.dim == 0) {
      c.vertex.resize(static_cast<std::size_t>(complex.count(0)));
      for (std::size_t v = 0; v < c.vertex.size(); ++v) c.vertex[v] = paint(v);
    } else if (field.dim == 1) {
      for (CellId e : line_edges) c.line.push_back(paint(static_cast<std::size_t>(e)));
    }
  }
  // Highlighted cells: their surface faces (a 3-cell's boundary faces).
  if (!style.highlight.empty()) {
    std::unordered_set<CellId> faces, volumes;
    for (const auto& [dim, id] : style.highlight) {
      TC_REQUIRE(dim >= 0 && dim <= complex.dimension() && id >= 0 && id < complex.count(dim), IndexError,
                 "highlight: no cell (" << dim << ", " << id << ")");
      if (dim == 2) faces.insert(id);
      if (dim == 3) volumes.insert(id);
    }
    for (std::size_t k = 0; k < t.faces.size(); ++k)
      if (faces.contains(t.faces[k]) || (!t.face_volume.empty() && volumes.contains(t.face_volume[k])))
        c.face[k] = style.highlight_color;
  }
  return c;
}

}  // namespace topocoll::render::detail
