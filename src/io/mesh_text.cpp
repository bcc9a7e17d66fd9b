#include "topocoll/io/mesh_text.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/check.hpp"
#include "topocoll/complex/builders.hpp"

namespace topocoll {

namespace {

std::string lowered_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

/// Points and polygons as read, before unused points are dropped.
struct PolygonMesh {
  std::vector<double> points;  // x, y, z per point
  std::vector<std::int64_t> offsets{0};
  std::vector<CellId> corners;
};

class TextReader {
 public:
  explicit TextReader(const std::filesystem::path& path) : path_(path), in_(path) {
    TC_REQUIRE(in_, IoError, path_.string() << ": cannot open the mesh file");
  }

  /// The next line that is neither empty nor a comment (# ...), its words split.
  bool next(std::vector<std::string>& words) {
    std::string line;
    while (std::getline(in_, line)) {
      ++line_;
      if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
      std::istringstream split(line);
      words.clear();
      for (std::string w; split >> w;) words.push_back(w);
      if (!words.empty()) return true;
    }
    return false;
  }

  [[noreturn]] void fail(const std::string& message) const {
    TC_FAIL(IoError, path_.string() << ":" << line_ << ": " << message);
  }

  double real(const std::string& word) const {
    double v = 0;
    const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), v);
    if (ec != std::errc() || end != word.data() + word.size()) fail("'" + word + "' is not a number");
    if (!std::isfinite(v)) fail("the coordinate " + word + " is not finite");
    return v;
  }

  std::int64_t integer(const std::string& word) const {
    std::int64_t v = 0;
    const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), v);
    if (ec != std::errc() || end != word.data() + word.size()) fail("'" + word + "' is not an integer");
    return v;
  }

  int line() const { return line_; }

 private:
  std::filesystem::path path_;
  std::ifstream in_;
  int line_ = 0;
};

void add_point(PolygonMesh& m, TextReader& r, const std::vector<std::string>& words, std::size_t first) {
  if (words.size() < first + 2 || words.size() > first + 4)
    r.fail("a vertex has 2 or 3 coordinates (an OBJ w is allowed), here " +
           std::to_string(words.size() - first));
  for (std::size_t k = 0; k < 3; ++k)
    m.points.push_back(first + k < words.size() && k < 3 ? r.real(words[first + k]) : 0.0);
}

void end_polygon(PolygonMesh& m, TextReader& r) {
  const std::int64_t n = static_cast<std::int64_t>(m.corners.size()) - m.offsets.back();
  if (n < 3) r.fail("a face has " + std::to_string(n) + " corners (at least 3)");
  m.offsets.push_back(static_cast<std::int64_t>(m.corners.size()));
}

PolygonMesh read_obj(TextReader& r) {
  PolygonMesh m;
  std::vector<std::string> w;
  while (r.next(w)) {
    if (w[0] == "v") {
      add_point(m, r, w, 1);
    } else if (w[0] == "f") {
      const auto count = static_cast<std::int64_t>(m.points.size() / 3);
      for (std::size_t k = 1; k < w.size(); ++k) {
        // "7", "7/2", "7//3", "7/2/3": the vertex index comes first; negative ones count back.
        const std::int64_t i = r.integer(w[k].substr(0, w[k].find('/')));
        const std::int64_t at = i > 0 ? i - 1 : count + i;
        if (i == 0 || at < 0 || at >= count)
          r.fail("the face names vertex " + std::to_string(i) + ", and " + std::to_string(count) +
                 " vertices are defined before it");
        m.corners.push_back(static_cast<CellId>(at));
      }
      end_polygon(m, r);
    }
    // vt, vn, g, o, s, usemtl, mtllib, l: not part of the complex.
  }
  return m;
}

PolygonMesh read_off(TextReader& r) {
  PolygonMesh m;
  std::vector<std::string> w;
  if (!r.next(w) || (w[0] != "OFF" && w[0].rfind("OFF", 0) != 0)) r.fail("an OFF file starts with OFF");
  std::vector<std::string> counts(w.begin() + 1, w.end());
  if (counts.empty() && !r.next(counts)) r.fail("the counts (vertices faces edges) are missing");
  if (counts.size() < 2) r.fail("expected the counts: vertices faces [edges]");
  const std::int64_t nv = r.integer(counts[0]), nf = r.integer(counts[1]);
  if (nv < 0 || nf < 0 || nv > 100'000'000 || nf > 100'000'000)
    r.fail("counts of " + counts[0] + " vertices and " + counts[1] + " faces are out of range");
  for (std::int64_t v = 0; v < nv; ++v) {
    if (!r.next(w))
      r.fail("the file ends after " + std::to_string(v) + " of " + std::to_string(nv) + " vertices");
    if (w.size() < 3) r.fail("a vertex has 3 coordinates");
    add_point(m, r, {w.begin(), w.begin() + 3}, 0);
  }
  for (std::int64_t f = 0; f < nf; ++f) {
    if (!r.next(w))
      r.fail("the file ends after " + std::to_string(f) + " of " + std::to_string(nf) + " faces");
    const std::int64_t n = r.integer(w[0]);
    if (n < 0 || static_cast<std::size_t>(n) + 1 > w.size())
      r.fail("the face lists fewer corners than its count");
    for (std::int64_t k = 1; k <= n; ++k) {
      const std::int64_t at = r.integer(w[static_cast<std::size_t>(k)]);
      if (at < 0 || at >= nv)
        r.fail("the face names vertex " + std::to_string(at) + " of " + std::to_string(nv));
      m.corners.push_back(static_cast<CellId>(at));
    }
    end_polygon(m, r);  // colours after the corners are ignored
  }
  return m;
}

/// Drops the points no polygon uses, renumbering the corners.
void drop_unused_points(PolygonMesh& m) {
  std::vector<CellId> renamed(m.points.size() / 3, -1);
  std::vector<double> kept;
  for (CellId& c : m.corners) {
    auto& r = renamed[static_cast<std::size_t>(c)];
    if (r < 0) {
      r = static_cast<CellId>(kept.size() / 3);
      kept.insert(kept.end(), m.points.begin() + 3 * c, m.points.begin() + 3 * c + 3);
    }
    c = r;
  }
  m.points = std::move(kept);
}

}  // namespace

bool is_mesh_text(const std::filesystem::path& path) {
  const std::string ext = lowered_extension(path);
  return ext == ".obj" || ext == ".off";
}

Complex read_mesh_text(const std::filesystem::path& path) {
  TC_REQUIRE(is_mesh_text(path), IoError,
             path.string() << ": read_mesh_text reads .obj and .off files; other mesh formats load through "
                              "Python (topocoll.read_mesh, with meshio)");
  TextReader r(path);
  PolygonMesh m = lowered_extension(path) == ".obj" ? read_obj(r) : read_off(r);
  TC_REQUIRE(m.offsets.size() > 1, IoError, path.string() << ": the mesh has no faces");
  drop_unused_points(m);
  try {
    return from_polygons(m.points, 3, m.offsets, m.corners);
  } catch (const std::exception& e) {
    TC_FAIL(IoError, path.string() << ": the faces do not describe a valid surface: " << e.what());
  }
}

}  // namespace topocoll
