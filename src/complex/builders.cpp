#include "topocoll/complex/builders.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <unordered_map>

#include "core/check.hpp"

namespace topocoll {

namespace {

constexpr double max_cells = static_cast<double>(std::numeric_limits<Index>::max());

void check_length(double a, const char* where) {
  TC_REQUIRE(std::isfinite(a) && a > 0.0, ValueError,
             where << ": cell size a = " << a << " must be finite and > 0");
}

void check_size(CellId n, CellId minimum, const char* what, const char* where) {
  TC_REQUIRE(n >= minimum, ValueError,
             where << ": " << what << " = " << n << " must be at least " << minimum);
}

/// Refuses sizes whose cells do not fit 32-bit ids or whose map would not fit in
/// this machine's memory, before allocating anything.
void check_budget(double largest_count, double bytes, const char* where) {
  TC_REQUIRE(largest_count <= max_cells, ValueError,
             where << ": " << largest_count << " cells of one dimension exceed the limit of " << max_cells);
  const double ram =
      static_cast<double>(sysconf(_SC_PHYS_PAGES)) * static_cast<double>(sysconf(_SC_PAGE_SIZE));
  TC_REQUIRE(ram <= 0 || bytes < ram, ValueError,
             where << ": this complex would need about " << bytes / 1e9 << " GB, more than this machine's "
                   << ram / 1e9 << " GB");
}

/// Ids of the sheet's cells, x (i) slowest so that the cells at x = nx come last.
struct SheetIds {
  CellId nx, ny;
  CellId edges_per_i() const { return 5 * ny + 3; }
  CellId faces_per_i() const { return 4 * ny + 1; }
  Index v(CellId i, CellId j, CellId k) const { return static_cast<Index>((i * (ny + 1) + j) * 2 + k); }
  Index ey(CellId i, CellId j, CellId k) const { return static_cast<Index>(i * edges_per_i() + 2 * j + k); }
  Index ez(CellId i, CellId j) const { return static_cast<Index>(i * edges_per_i() + 2 * ny + j); }
  Index ex(CellId i, CellId j, CellId k) const {
    return static_cast<Index>(i * edges_per_i() + 3 * ny + 1 + 2 * j + k);
  }
  Index fyz(CellId i, CellId j) const { return static_cast<Index>(i * faces_per_i() + j); }
  Index fxy(CellId i, CellId j, CellId k) const {
    return static_cast<Index>(i * faces_per_i() + ny + 2 * j + k);
  }
  Index fxz(CellId i, CellId j) const { return static_cast<Index>(i * faces_per_i() + 3 * ny + j); }
};

/// Ids of the grid's cells, x (i) slowest.
struct GridIds {
  CellId nx, ny;
  CellId edges_per_i() const { return 2 * ny + 1; }
  Index v(CellId i, CellId j) const { return static_cast<Index>(i * (ny + 1) + j); }
  Index ey(CellId i, CellId j) const { return static_cast<Index>(i * edges_per_i() + j); }
  Index ex(CellId i, CellId j) const { return static_cast<Index>(i * edges_per_i() + ny + j); }
};

void push2(Csr& csr, Index a, Index b) {
  csr.indices.push_back(a);
  csr.indices.push_back(b);
  csr.offsets.push_back(static_cast<std::int64_t>(csr.indices.size()));
}

void push4(Csr& csr, Index a, Index b, Index c, Index d) {
  csr.indices.insert(csr.indices.end(), {a, b, c, d});
  csr.offsets.push_back(static_cast<std::int64_t>(csr.indices.size()));
}

IncidenceData grid_incidence(CellId nx, CellId ny) {
  const GridIds id{nx, ny};
  IncidenceData in;
  in.dimension = 2;
  in.vertices = (nx + 1) * (ny + 1);
  Csr& edges = in.faces[1];
  for (CellId i = 0; i <= nx; ++i) {
    for (CellId j = 0; j < ny; ++j) push2(edges, id.v(i, j), id.v(i, j + 1));
    if (i < nx)
      for (CellId j = 0; j <= ny; ++j) push2(edges, id.v(i, j), id.v(i + 1, j));
  }
  Csr& faces = in.faces[2];
  for (CellId i = 0; i < nx; ++i)
    for (CellId j = 0; j < ny; ++j) push4(faces, id.ex(i, j), id.ey(i + 1, j), id.ex(i, j + 1), id.ey(i, j));
  return in;
}

}  // namespace

IncidenceData sheet_incidence(CellId nx, CellId ny) {
  check_size(nx, 1, "nx", "sheet");
  check_size(ny, 1, "ny", "sheet");
  const double cubes = static_cast<double>(nx) * static_cast<double>(ny);
  // 24 darts of 80 bytes per cube dominate; the rest is attributes and the incidence.
  check_budget(5.0 * (cubes + static_cast<double>(nx) + static_cast<double>(ny) + 1), cubes * 2600.0,
               "sheet");
  const SheetIds id{nx, ny};
  IncidenceData in;
  in.dimension = 3;
  in.vertices = 2 * (nx + 1) * (ny + 1);
  Csr& edges = in.faces[1];
  const CellId n_edges = nx * id.edges_per_i() + 3 * ny + 1;
  edges.offsets.reserve(static_cast<std::size_t>(n_edges) + 1);
  edges.indices.reserve(2 * static_cast<std::size_t>(n_edges));
  for (CellId i = 0; i <= nx; ++i) {
    for (CellId j = 0; j < ny; ++j)
      for (CellId k = 0; k < 2; ++k) push2(edges, id.v(i, j, k), id.v(i, j + 1, k));
    for (CellId j = 0; j <= ny; ++j) push2(edges, id.v(i, j, 0), id.v(i, j, 1));
    if (i < nx)
      for (CellId j = 0; j <= ny; ++j)
        for (CellId k = 0; k < 2; ++k) push2(edges, id.v(i, j, k), id.v(i + 1, j, k));
  }
  Csr& faces = in.faces[2];
  const CellId n_faces = nx * id.faces_per_i() + ny;
  faces.offsets.reserve(static_cast<std::size_t>(n_faces) + 1);
  faces.indices.reserve(4 * static_cast<std::size_t>(n_faces));
  for (CellId i = 0; i <= nx; ++i) {
    for (CellId j = 0; j < ny; ++j)
      push4(faces, id.ey(i, j, 0), id.ez(i, j + 1), id.ey(i, j, 1), id.ez(i, j));
    if (i == nx) break;
    for (CellId j = 0; j < ny; ++j)
      for (CellId k = 0; k < 2; ++k)
        push4(faces, id.ex(i, j, k), id.ey(i + 1, j, k), id.ex(i, j + 1, k), id.ey(i, j, k));
    for (CellId j = 0; j <= ny; ++j)
      push4(faces, id.ex(i, j, 0), id.ez(i + 1, j), id.ex(i, j, 1), id.ez(i, j));
  }
  Csr& volumes = in.faces[3];
  volumes.offsets.reserve(static_cast<std::size_t>(nx * ny) + 1);
  volumes.indices.reserve(6 * static_cast<std::size_t>(nx * ny));
  for (CellId i = 0; i < nx; ++i)
    for (CellId j = 0; j < ny; ++j) {
      volumes.indices.insert(volumes.indices.end(), {id.fyz(i, j), id.fyz(i + 1, j), id.fxy(i, j, 0),
                                                     id.fxy(i, j, 1), id.fxz(i, j), id.fxz(i, j + 1)});
      volumes.offsets.push_back(static_cast<std::int64_t>(volumes.indices.size()));
    }
  return in;
}

std::vector<double> sheet_positions(CellId nx, CellId ny, double a) {
  check_length(a, "sheet");
  std::vector<double> p;
  p.reserve(static_cast<std::size_t>(6 * (nx + 1) * (ny + 1)));
  for (CellId i = 0; i <= nx; ++i)
    for (CellId j = 0; j <= ny; ++j)
      for (CellId k = 0; k < 2; ++k)
        p.insert(p.end(),
                 {static_cast<double>(i) * a, static_cast<double>(j) * a, static_cast<double>(k) * a});
  return p;
}

Complex sheet(CellId nx, CellId ny, double a) {
  check_length(a, "sheet");
  const IncidenceData in = sheet_incidence(nx, ny);
  return Complex::from_incidence(in, sheet_positions(nx, ny, a), 3);
}

std::array<double, 3> wedge_position(CellId i, CellId j, int k, CellId nx, double a) {
  const double theta = 2.0 * std::numbers::pi / static_cast<double>(nx);
  const double R = static_cast<double>(nx) * a / (2.0 * std::numbers::pi);
  const double r = R - static_cast<double>(k) * a;
  const double angle = static_cast<double>(i) * theta;
  return {r * std::sin(angle), static_cast<double>(j) * a, R - r * std::cos(angle)};
}

Complex closed_ring_of_cubes(CellId n, CellId ny, double a) {
  check_size(n, 3, "n", "closed_ring_of_cubes");
  check_length(a, "closed_ring_of_cubes");
  const IncidenceData in = sheet_incidence(n, ny);
  std::vector<double> p;
  for (CellId i = 0; i <= n; ++i)
    for (CellId j = 0; j <= ny; ++j)
      for (int k = 0; k < 2; ++k) {
        const auto w = wedge_position(i, j, k, n, a);
        p.insert(p.end(), w.begin(), w.end());
      }
  Complex c = Complex::from_incidence(in, p, 3);
  const SheetIds id{n, ny};
  std::vector<SewPair> pairs;
  for (CellId j = 0; j < ny; ++j) pairs.push_back({id.fyz(0, j), id.fyz(n, j), id.v(0, j, 0), id.v(n, j, 0)});
  c.sew(pairs);
  return c;
}

Complex grid(CellId nx, CellId ny, double a) {
  check_size(nx, 1, "nx", "grid");
  check_size(ny, 1, "ny", "grid");
  check_length(a, "grid");
  const double squares = static_cast<double>(nx) * static_cast<double>(ny);
  check_budget(2.0 * (squares + static_cast<double>(nx + ny) + 1), squares * 800.0, "grid");
  const IncidenceData in = grid_incidence(nx, ny);
  std::vector<double> p;
  p.reserve(static_cast<std::size_t>(2 * (nx + 1) * (ny + 1)));
  for (CellId i = 0; i <= nx; ++i)
    for (CellId j = 0; j <= ny; ++j)
      p.insert(p.end(), {static_cast<double>(i) * a, static_cast<double>(j) * a});
  return Complex::from_incidence(in, p, 2);
}

Complex ring(CellId n, double a) {
  check_size(n, 3, "n", "ring");
  check_length(a, "ring");
  check_budget(3.0 * static_cast<double>(n), static_cast<double>(n) * 800.0, "ring");
  const IncidenceData in = grid_incidence(n, 1);
  std::vector<double> p;
  for (CellId i = 0; i <= n; ++i)
    for (int k = 0; k < 2; ++k) {
      const auto w = wedge_position(i, 0, k, n, a);
      p.insert(p.end(), {w[0], w[2]});
    }
  Complex c = Complex::from_incidence(in, p, 2);
  const GridIds id{n, 1};
  c.sew(id.ey(0, 0), id.ey(n, 0), id.v(0, 0), id.v(n, 0));
  return c;
}

Complex line(CellId n, double a) {
  check_size(n, 1, "n", "line");
  check_length(a, "line");
  check_budget(static_cast<double>(n), static_cast<double>(n) * 64.0, "line");
  IncidenceData in;
  in.dimension = 1;
  in.vertices = n;
  for (CellId i = 0; i + 1 < n; ++i) push2(in.faces[1], static_cast<Index>(i), static_cast<Index>(i + 1));
  std::vector<double> p(static_cast<std::size_t>(n));
  for (CellId i = 0; i < n; ++i) p[static_cast<std::size_t>(i)] = static_cast<double>(i) * a;
  return Complex::from_incidence(in, p, 1);
}

namespace {

struct PairHash {
  std::size_t operator()(std::uint64_t key) const {
    return std::hash<std::uint64_t>()(key * 0x9E3779B97F4A7C15ull);
  }
};

/// Numbers the edges of polygon loops by their (unordered) vertex pairs.
class EdgeNumbering {
 public:
  explicit EdgeNumbering(Csr& edges) : edges_(edges) {}
  Index operator()(Index a, Index b) {
    const auto lo = static_cast<std::uint64_t>(std::min(a, b)),
               hi = static_cast<std::uint64_t>(std::max(a, b));
    auto [it, inserted] = ids_.try_emplace((lo << 32) | hi, static_cast<Index>(edges_.rows()));
    if (inserted) push2(edges_, a, b);
    return it->second;
  }

 private:
  Csr& edges_;
  std::unordered_map<std::uint64_t, Index, PairHash> ids_;
};

void check_points(std::span<const double> points, int point_dim, const char* where) {
  TC_REQUIRE(point_dim >= 1 && point_dim <= 3, ValueError,
             where << ": points must have 1, 2 or 3 coordinates, not " << point_dim);
  TC_REQUIRE(points.size() % static_cast<std::size_t>(point_dim) == 0, ValueError,
             where << ": " << points.size() << " coordinates are not a multiple of " << point_dim);
}

}  // namespace

Complex from_polygons(std::span<const double> points, int point_dim, std::span<const std::int64_t> offsets,
                      std::span<const CellId> vertices) {
  check_points(points, point_dim, "from_polygons");
  const auto n = static_cast<CellId>(points.size() / static_cast<std::size_t>(point_dim));
  TC_REQUIRE(!offsets.empty() && offsets.front() == 0 &&
                 offsets.back() == static_cast<std::int64_t>(vertices.size()),
             ValueError, "from_polygons: offsets must start at 0 and end at the number of vertex ids");
  IncidenceData in;
  in.dimension = 2;
  in.vertices = n;
  EdgeNumbering edge(in.faces[1]);
  for (std::size_t p = 0; p + 1 < offsets.size(); ++p) {
    const std::int64_t b = offsets[p], e = offsets[p + 1];
    TC_REQUIRE(e - b >= 3, ValueError,
               "from_polygons: polygon " << p << " has " << e - b << " vertices, fewer than 3");
    std::vector<Index> loop;
    for (std::int64_t i = b; i < e; ++i) {
      const CellId v = vertices[static_cast<std::size_t>(i)];
      TC_REQUIRE(v >= 0 && v < n, IndexError,
                 "from_polygons: polygon " << p << " uses vertex " << v << ", out of range (there are " << n
                                           << " points)");
      loop.push_back(static_cast<Index>(v));
    }
    // Sorted, so that a polygon of a million corners is checked in n log n, not n^2.
    std::vector<Index> sorted = loop;
    std::sort(sorted.begin(), sorted.end());
    const auto repeat = std::adjacent_find(sorted.begin(), sorted.end());
    TC_REQUIRE(repeat == sorted.end(), ValueError,
               "from_polygons: polygon " << p << " repeats vertex " << *repeat);
    for (std::size_t i = 0; i < loop.size(); ++i)
      in.faces[2].indices.push_back(edge(loop[i], loop[(i + 1) % loop.size()]));
    in.faces[2].offsets.push_back(static_cast<std::int64_t>(in.faces[2].indices.size()));
  }
  return Complex::from_incidence(in, points, point_dim);
}

Complex from_arrays(std::span<const double> points, int point_dim, std::span<const CellId> cells,
                    CellShape shape) {
  check_points(points, point_dim, "from_arrays");
  const auto k = static_cast<std::size_t>(shape);
  TC_REQUIRE(k == 3 || k == 4 || k == 8, ValueError,
             "from_arrays: unknown cell shape with " << k << " vertices");
  TC_REQUIRE(cells.size() % k == 0, ValueError,
             "from_arrays: " << cells.size() << " vertex ids are not a multiple of " << k);
  if (shape != CellShape::hexahedron) {
    std::vector<std::int64_t> offsets;
    for (std::size_t c = 0; c <= cells.size() / k; ++c) offsets.push_back(static_cast<std::int64_t>(c * k));
    return from_polygons(points, point_dim, offsets, cells);
  }
  const auto n = static_cast<CellId>(points.size() / static_cast<std::size_t>(point_dim));
  // The six faces of a VTK hexahedron, each turning outwards for a right-handed cell.
  static constexpr int hex_faces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                          {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  IncidenceData in;
  in.dimension = 3;
  in.vertices = n;
  EdgeNumbering edge(in.faces[1]);
  std::unordered_map<std::string, Index> face_ids;  // key: the sorted vertex ids
  for (std::size_t c = 0; c < cells.size() / 8; ++c) {
    const CellId* h = cells.data() + 8 * c;
    for (int i = 0; i < 8; ++i) {
      TC_REQUIRE(h[i] >= 0 && h[i] < n, IndexError,
                 "from_arrays: hexahedron " << c << " uses vertex " << h[i] << ", out of range (there are "
                                            << n << " points)");
      for (int j = 0; j < i; ++j)
        TC_REQUIRE(h[i] != h[j], ValueError, "from_arrays: hexahedron " << c << " repeats vertex " << h[i]);
    }
    for (const auto& f : hex_faces) {
      std::array<Index, 4> loop;
      for (int i = 0; i < 4; ++i) loop[static_cast<std::size_t>(i)] = static_cast<Index>(h[f[i]]);
      std::array<Index, 4> key = loop;
      std::sort(key.begin(), key.end());
      const std::string key_bytes(reinterpret_cast<const char*>(key.data()), sizeof key);
      auto [it, inserted] = face_ids.try_emplace(key_bytes, static_cast<Index>(in.faces[2].rows()));
      if (inserted) {
        for (int i = 0; i < 4; ++i)
          in.faces[2].indices.push_back(
              edge(loop[static_cast<std::size_t>(i)], loop[static_cast<std::size_t>((i + 1) % 4)]));
        in.faces[2].offsets.push_back(static_cast<std::int64_t>(in.faces[2].indices.size()));
      }
      in.faces[3].indices.push_back(it->second);
    }
    in.faces[3].offsets.push_back(static_cast<std::int64_t>(in.faces[3].indices.size()));
  }
  return Complex::from_incidence(in, points, point_dim);
}

Complex icosahedron() {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0, s = 1.0 / std::sqrt(1.0 + t * t);
  const std::vector<double> p = {-1, t,  0,  1, t, 0,  -1, -t, 0,  1, -t, 0, 0,  -1, t,  0,  1, t,
                                 0,  -1, -t, 0, 1, -t, t,  0,  -1, t, 0,  1, -t, 0,  -1, -t, 0, 1};
  std::vector<double> unit(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) unit[i] = p[i] * s;
  const std::vector<CellId> tri = {0, 11, 5,  0, 5,  1, 0, 1, 7, 0, 7,  10, 0, 10, 11, 1, 5, 9, 5, 11,
                                   4, 11, 10, 2, 10, 7, 6, 7, 1, 8, 3,  9,  4, 3,  4,  2, 3, 2, 6, 3,
                                   6, 8,  3,  8, 9,  4, 9, 5, 2, 4, 11, 6,  2, 10, 8,  6, 7, 9, 8, 1};
  return from_arrays(unit, 3, tri, CellShape::triangle);
}

Complex cube_surface(double a) {
  check_length(a, "cube_surface");
  std::vector<double> p;
  for (int v = 0; v < 8; ++v) p.insert(p.end(), {a * (v & 1), a * ((v >> 1) & 1), a * ((v >> 2) & 1)});
  const std::vector<CellId> quads = {0, 2, 3, 1, 4, 5, 7, 6, 0, 1, 5, 4, 2, 6, 7, 3, 0, 4, 6, 2, 1, 3, 7, 5};
  return from_arrays(p, 3, quads, CellShape::quad);
}

Complex triangle(double a) {
  check_length(a, "triangle");
  const std::vector<double> p = {0, 0, a, 0, a / 2, a * std::sqrt(3.0) / 2};
  const std::vector<CellId> tri = {0, 1, 2};
  return from_arrays(p, 2, tri, CellShape::triangle);
}

}  // namespace topocoll
