#include "topocoll/io/time_series.hpp"

#include <fcntl.h>
#include <stdio.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "core/atomic_path.hpp"
#include "core/check.hpp"
#include "io/hdf5_file.hpp"

namespace topocoll {

namespace {

constexpr const char* position_names[3] = {"px", "py", "pz"};

/// How one topology is shown in XDMF.
struct XdmfTopology {
  std::string type;  // Hexahedron, Quadrilateral, Triangle, Mixed, Polyline
  int grid_dim = 0;  // the dimension whose cells the grid shows
  std::int64_t elements = 0;
  std::vector<std::int64_t> connectivity;
  std::vector<hsize_t> dims;  // of the connectivity dataset
};

std::vector<double> points_of(const Complex& c) {
  const auto n = static_cast<std::size_t>(c.count(0));
  std::vector<double> xyz(3 * n, 0.0);
  for (int k = 0; k < 3; ++k) {
    const Column* column = c.fields(0).find(position_names[k]);
    if (!column || column->type() != FieldType::float64()) continue;
    auto p = column->values<double>();
    for (std::size_t v = 0; v < n; ++v) xyz[3 * v + static_cast<std::size_t>(k)] = p[v];
  }
  return xyz;
}

using Vec3 = std::array<double, 3>;
Vec3 sub(Vec3 a, Vec3 b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
double dot(Vec3 a, Vec3 b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/// The 8 vertices of a hexahedral 3-cell in VTK order, or false if the cell is not
/// a hexahedron (6 quads, 8 vertices, 12 edges). The bottom quad is the cell's
/// lowest 2-cell; it turns so that its normal points to the top, as VTK wants.
bool vtk_hexahedron(const View& view, const std::vector<double>& xyz, std::size_t c,
                    std::array<std::int64_t, 8>& out) {
  auto faces = view.faces(3).row(c);
  if (faces.size() != 6 || view.incident(3, 0).row_size(c) != 8 || view.incident(3, 1).row_size(c) != 12)
    return false;
  for (Index f : faces)
    if (view.loops().row_size(static_cast<std::size_t>(f)) != 4) return false;
  auto bottom = view.loops().row(static_cast<std::size_t>(faces[0]));
  auto bottom_edges = view.faces(2).row(static_cast<std::size_t>(faces[0]));
  std::array<Index, 4> b{bottom[0], bottom[1], bottom[2], bottom[3]}, t{-1, -1, -1, -1};
  for (Index e : view.incident(3, 1).row(c)) {
    if (std::find(bottom_edges.begin(), bottom_edges.end(), e) != bottom_edges.end()) continue;
    auto ends = view.faces(1).row(static_cast<std::size_t>(e));
    for (int i = 0; i < 4; ++i) {
      if (ends[0] == b[static_cast<std::size_t>(i)]) t[static_cast<std::size_t>(i)] = ends[1];
      if (ends[1] == b[static_cast<std::size_t>(i)]) t[static_cast<std::size_t>(i)] = ends[0];
    }
  }
  if (std::find(t.begin(), t.end(), -1) != t.end()) return false;
  auto p = [&](Index v) {
    return Vec3{xyz[3 * static_cast<std::size_t>(v)], xyz[3 * static_cast<std::size_t>(v) + 1],
                xyz[3 * static_cast<std::size_t>(v) + 2]};
  };
  // Newell's normal of the bottom quad against the direction to the top.
  Vec3 normal{0, 0, 0}, up{0, 0, 0};
  for (int i = 0; i < 4; ++i) {
    const Vec3 u = p(b[static_cast<std::size_t>(i)]), w = p(b[static_cast<std::size_t>((i + 1) % 4)]);
    normal[0] += (u[1] - w[1]) * (u[2] + w[2]);
    normal[1] += (u[2] - w[2]) * (u[0] + w[0]);
    normal[2] += (u[0] - w[0]) * (u[1] + w[1]);
    const Vec3 rise = sub(p(t[static_cast<std::size_t>(i)]), p(b[static_cast<std::size_t>(i)]));
    for (int k = 0; k < 3; ++k) up[static_cast<std::size_t>(k)] += rise[static_cast<std::size_t>(k)];
  }
  if (dot(normal, up) < 0) {
    std::swap(b[1], b[3]);
    std::swap(t[1], t[3]);
  }
  for (int i = 0; i < 4; ++i) {
    out[static_cast<std::size_t>(i)] = b[static_cast<std::size_t>(i)];
    out[static_cast<std::size_t>(i + 4)] = t[static_cast<std::size_t>(i)];
  }
  return true;
}

XdmfTopology polygons(const View& view) {
  XdmfTopology topo;
  topo.grid_dim = 2;
  const Csr& loops = view.loops();
  topo.elements = static_cast<std::int64_t>(loops.rows());
  std::set<std::size_t> sizes;
  for (std::size_t f = 0; f < loops.rows(); ++f) sizes.insert(loops.row_size(f));
  if (sizes.size() == 1 && (*sizes.begin() == 3 || *sizes.begin() == 4)) {
    const std::size_t k = *sizes.begin();
    topo.type = k == 3 ? "Triangle" : "Quadrilateral";
    topo.connectivity.assign(loops.indices.begin(), loops.indices.end());
    topo.dims = {loops.rows(), k};
    return topo;
  }
  // XDMF mixed topology: a polygon is written as 3, its vertex count, its vertices.
  topo.type = "Mixed";
  for (std::size_t f = 0; f < loops.rows(); ++f) {
    topo.connectivity.push_back(3);
    topo.connectivity.push_back(static_cast<std::int64_t>(loops.row_size(f)));
    for (Index v : loops.row(f)) topo.connectivity.push_back(v);
  }
  topo.dims = {topo.connectivity.size()};
  return topo;
}

XdmfTopology xdmf_topology(const View& view, const std::vector<double>& xyz) {
  const int D = view.dimension();
  if (D == 1) {
    XdmfTopology topo;
    topo.type = "Polyline";
    topo.grid_dim = 1;
    topo.elements = view.count(1);
    topo.connectivity.assign(view.faces(1).indices.begin(), view.faces(1).indices.end());
    topo.dims = {static_cast<hsize_t>(view.count(1)), 2};
    return topo;
  }
  if (D == 2) return polygons(view);
  XdmfTopology topo;
  topo.type = "Hexahedron";
  topo.grid_dim = 3;
  topo.elements = view.count(3);
  std::array<std::int64_t, 8> hex;
  for (std::size_t c = 0; c < static_cast<std::size_t>(view.count(3)); ++c) {
    if (!vtk_hexahedron(view, xyz, c, hex)) return polygons(view);  // not all hexahedra: show the 2-cells
    topo.connectivity.insert(topo.connectivity.end(), hex.begin(), hex.end());
  }
  topo.dims = {static_cast<hsize_t>(view.count(3)), 8};
  return topo;
}

struct Frame {
  double time;
  std::size_t topology;
  std::vector<std::pair<int, std::string>> fields;  // (dimension, name) written
  std::vector<std::string> vectors;                 // vertex vectors written (velocity, ...)
};

struct TopologyRecord {
  std::string type;
  int grid_dim;
  std::int64_t elements;
  std::vector<hsize_t> dims;
  std::int64_t vertices;
};

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char ch : s) {
    switch (ch) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += ch;
    }
  }
  return out;
}

/// A field of a frame as the XDMF file refers to it: "d/name", its number type and
/// precision, and the dimensions of its dataset.
struct XdmfAttribute {
  std::string key, number_type, precision;
  std::vector<hsize_t> dims;
};

XdmfAttribute xdmf_attribute(int d, const std::string& name, const Column& c) {
  std::string number_type = "Float", precision = "8";
  switch (c.type().kind()) {
    case FieldKind::int64:
    case FieldKind::cell:
      number_type = "Int";
      break;
    case FieldKind::symbol:
      number_type = "Int", precision = "4";
      break;
    case FieldKind::boolean:
      number_type = "UChar", precision = "1";
      break;
    default:
      break;
  }
  std::vector<hsize_t> dims{c.rows()};
  if (c.type().width() > 1) dims.push_back(static_cast<hsize_t>(c.type().width()));
  return {std::to_string(d) + "/" + name, number_type, precision, dims};
}

/// The column's values as a dataset at `path`, its type name as an attribute.
void write_column(io::File& f, const std::string& path, const Column& c) {
  const hsize_t rows = c.rows();
  const hsize_t width = static_cast<hsize_t>(c.type().width());
  switch (c.type().kind()) {
    case FieldKind::float64:
    case FieldKind::vector: {
      auto v = c.values<double>();
      f.write(path, std::vector<double>(v.begin(), v.end()),
              width > 1 ? std::vector<hsize_t>{rows, width} : std::vector<hsize_t>{rows});
      break;
    }
    case FieldKind::int64:
    case FieldKind::cell: {
      auto v = c.values<std::int64_t>();
      f.write(path, std::vector<std::int64_t>(v.begin(), v.end()), {rows});
      break;
    }
    case FieldKind::symbol: {
      auto v = c.values<std::int32_t>();
      f.write(path, std::vector<std::int32_t>(v.begin(), v.end()), {rows});
      break;
    }
    case FieldKind::boolean: {
      auto v = c.values<std::uint8_t>();
      f.write(path, std::vector<std::uint8_t>(v.begin(), v.end()), {rows});
      break;
    }
  }
  f.set_attribute(path, "type", c.type().name());
}

/// The fields a frame holds: those the options name, or every vertex field but the
/// positions and every field of the cells the grid shows.
std::vector<std::pair<int, std::string>> fields_to_write(const TimeSeriesOptions& options,
                                                         const Complex& complex, int grid_dim) {
  std::vector<std::pair<int, std::string>> wanted = options.fields;
  if (wanted.empty())
    for (int d : {0, grid_dim})
      for (const auto& c : complex.fields(d).columns())
        if (!(d == 0 && (c->name() == "px" || c->name() == "py" || c->name() == "pz")))
          wanted.emplace_back(d, c->name());
  return wanted;
}

/// One <DataItem> pointing into the HDF5 file.
std::string xdmf_data_item(const std::string& h5_name, const std::string& path,
                           const std::vector<hsize_t>& dims, const std::string& number_type,
                           const std::string& precision) {
  std::ostringstream o;
  o << "<DataItem Dimensions=\"";
  for (std::size_t i = 0; i < dims.size(); ++i) o << (i ? " " : "") << dims[i];
  o << "\" NumberType=\"" << number_type << "\" Precision=\"" << precision << "\" Format=\"HDF\">"
    << xml_escape(h5_name) << ":" << xml_escape(path) << "</DataItem>";
  return o.str();
}

/// Swaps the names of two files at once (Linux's renameat2); false where the
/// system or the file system cannot.
bool exchange_names(const std::filesystem::path& a, const std::filesystem::path& b) {
#ifdef RENAME_EXCHANGE
  return ::renameat2(AT_FDCWD, a.c_str(), AT_FDCWD, b.c_str(), RENAME_EXCHANGE) == 0;
#else
  return false;
#endif
}

void replace_attribute(io::File& f, const std::string& name, const std::string& value) {
  if (H5Aexists_by_name(f.id(), "/", name.c_str(), H5P_DEFAULT) > 0)
    H5Adelete_by_name(f.id(), "/", name.c_str(), H5P_DEFAULT);
  f.set_attribute("/", name, value);
}

/// Copies the object at `path` (a frame or a topology group, with its contents)
/// from `from` into `to`.
void copy_object(const io::File& from, io::File& to, const std::string& path) {
  if (H5Ocopy(from.id(), path.c_str(), to.id(), path.c_str(), H5P_DEFAULT, H5P_DEFAULT) < 0)
    to.fail(path, "cannot copy it from '" + from.label() + "' into the working copy");
}

std::filesystem::path xdmf_path_of(std::filesystem::path h5) {
  return h5.replace_extension(".xdmf");
}

/// Writes `text` to `path` through a temporary file, replacing it at once.
void write_text_atomically(const std::filesystem::path& path, const std::string& text) {
  core::AtomicPath file(path);
  {
    std::ofstream out(file.temporary());
    out << text;
    out.flush();
    TC_REQUIRE(out.good(), IoError, "cannot write '" << path.string() << "'");
  }
  file.commit();
}

}  // namespace

struct TimeSeriesWriter::State {
  std::filesystem::path path;
  TimeSeriesOptions options;
  core::AtomicPath h5;
  std::unique_ptr<io::QuietErrors> quiet;
  std::unique_ptr<io::File> file;
  std::weak_ptr<const View> last_view;
  std::vector<TopologyRecord> topologies;
  std::vector<Frame> frames;
  std::vector<std::vector<XdmfAttribute>> frame_attributes;
  bool failed = false;
  bool closed = false;
  int dimension = -1;
  // What the file under the final name holds (none before the first flush).
  bool published = false;
  std::size_t published_frames = 0;
  std::size_t published_topologies = 0;
  std::size_t xdmf_frames = 0;  // the frames the published XDMF sidecar lists
  std::chrono::steady_clock::time_point last_flush = std::chrono::steady_clock::now();

  State(const std::filesystem::path& p, TimeSeriesOptions o) : path(p), options(std::move(o)), h5(p) {}

  void check_frame(const Complex& complex, double time) const;
  void write_topology(const View& view, const std::vector<double>& xyz);
  void write_frame(const Complex& complex, const View& view, const std::vector<double>& xyz, double time);
  std::string xdmf_document(std::size_t frame_count) const;
  void publish(bool complete);
  void reopen_working_copy();
  void reuse_old_copy();
  void catch_up(const std::filesystem::path& published_file);
  bool flush_due() const;
  void xdmf_frame(std::ostream& x, std::size_t n) const;
  void write_vectors(const Complex& complex, const std::string& base, Frame& frame);
};

void TimeSeriesWriter::State::check_frame(const Complex& complex, double time) const {
  TC_REQUIRE(!closed, IoError, "TimeSeriesWriter::write: the series '" << path.string() << "' is closed");
  TC_REQUIRE(std::isfinite(time), ValueError, "TimeSeriesWriter::write: time " << time << " is not finite");
  TC_REQUIRE(
      frames.empty() || time >= frames.back().time, ValueError,
      "TimeSeriesWriter::write: time " << time << " is before the previous frame's " << frames.back().time);
  TC_REQUIRE(dimension < 0 || dimension == complex.dimension(), ValueError,
             "TimeSeriesWriter::write: a series holds complexes of one dimension (" << dimension << ")");
}

/// The cells of a new topology (their faces) and its XDMF connectivity.
void TimeSeriesWriter::State::write_topology(const View& view, const std::vector<double>& xyz) {
  io::File& f = *file;
  const std::string base = "/topologies/" + std::to_string(topologies.size());
  for (int d = 1; d <= dimension; ++d) {
    const Csr& faces = view.faces(d);
    f.write(base + "/cells/" + std::to_string(d) + "/faces_offsets", faces.offsets, {faces.offsets.size()});
    f.write(base + "/cells/" + std::to_string(d) + "/faces",
            std::vector<std::int64_t>(faces.indices.begin(), faces.indices.end()), {faces.indices.size()});
  }
  const XdmfTopology topo = xdmf_topology(view, xyz);
  f.write(base + "/connectivity", topo.connectivity, topo.dims);
  f.set_attribute(base, "xdmf_type", topo.type);
  topologies.push_back({topo.type, topo.grid_dim, topo.elements, topo.dims, view.count(0)});
}

/// The points, time and fields of a frame on the latest topology.
void TimeSeriesWriter::State::write_frame(const Complex& complex, const View& view,
                                          const std::vector<double>& xyz, double time) {
  io::File& f = *file;
  const TopologyRecord& topo = topologies.back();
  Frame frame{time, topologies.size() - 1, {}, {}};
  const std::string base = "/frames/" + std::to_string(frames.size());
  f.write(base + "/points", xyz, {static_cast<hsize_t>(view.count(0)), 3});
  f.set_attribute(base, "time", time);
  f.set_attribute(base, "topology", static_cast<std::int64_t>(frame.topology));
  for (const auto& [d, name] : fields_to_write(options, complex, topo.grid_dim)) {
    TC_REQUIRE(d == 0 || d == topo.grid_dim, ValueError,
               "TimeSeriesWriter: field '" << name << "' of dimension " << d
                                           << " cannot be shown on the XDMF grid (dimensions 0 and "
                                           << topo.grid_dim << ")");
    write_column(f, base + "/fields/" + std::to_string(d) + "/" + name, complex.field(d, name));
    frame.fields.emplace_back(d, name);
  }
  write_vectors(complex, base, frame);
  frame_attributes.emplace_back();
  for (const auto& [d, name] : frame.fields)
    frame_attributes.back().push_back(xdmf_attribute(d, name, complex.field(d, name)));
  frames.push_back(std::move(frame));
}

bool TimeSeriesWriter::State::flush_due() const {
  const std::chrono::duration<double> since = std::chrono::steady_clock::now() - last_flush;
  return since.count() >= options.flush_seconds;
}

void TimeSeriesWriter::State::reopen_working_copy() {
  file = std::make_unique<io::File>(io::File::open_for_append(h5.temporary(), path.string()));
}

/// After the exchange the working name holds the file published two flushes ago,
/// which catches up. A reader that opened it then and still reads it holds HDF5's
/// lock on it, and must not see it change: the working copy is then a fresh copy
/// of the published file instead.
void TimeSeriesWriter::State::reuse_old_copy() {
  try {
    reopen_working_copy();
    catch_up(path);
    return;
  } catch (const IoError&) {
    file.reset();
  }
  std::filesystem::remove(h5.temporary());
  std::filesystem::copy_file(path, h5.temporary());
  reopen_working_copy();
}

/// The working copy (the file published two flushes ago) takes the frames and
/// topologies the last flush published.
void TimeSeriesWriter::State::catch_up(const std::filesystem::path& published_file) {
  const io::File from = io::File::open(published_file, path.string());
  for (std::size_t t = published_topologies; t < topologies.size(); ++t)
    copy_object(from, *file, "/topologies/" + std::to_string(t));
  for (std::size_t n = published_frames; n < frames.size(); ++n)
    copy_object(from, *file, "/frames/" + std::to_string(n));
}

/// Closes the working copy and gives it the final name, at once. A rename is the
/// commit point: before it the final name holds the previous flush, whole.
/// While running, the file it replaces (two flushes old) becomes the working copy
/// and catches up; the first flush replaces what was there before and copies itself.
void TimeSeriesWriter::State::publish(bool complete) {
  replace_attribute(*file, "status", complete ? "complete" : "running");
  file->close();
  const std::filesystem::path& working = h5.temporary();
  if (complete) {
    h5.commit();
  } else if (published && exchange_names(working, path)) {
    reuse_old_copy();
  } else {
    std::filesystem::rename(working, path);
    std::filesystem::copy_file(path, working, std::filesystem::copy_options::overwrite_existing);
    reopen_working_copy();
  }
  published = true;
  published_frames = frames.size();
  published_topologies = topologies.size();
  last_flush = std::chrono::steady_clock::now();
  // The sidecar lists every frame, so rewriting it at each flush would cost O(frames²)
  // in all: it is rewritten when it would grow by an eighth (O(frames) in all), and at
  // the end. It never names a frame the HDF5 file lacks.
  if (complete || published_frames - xdmf_frames >= std::max<std::size_t>(1, xdmf_frames / 8)) {
    write_text_atomically(xdmf_path_of(path), xdmf_document(published_frames));
    xdmf_frames = published_frames;
  }
}

std::string TimeSeriesWriter::State::xdmf_document(std::size_t frame_count) const {
  std::ostringstream x;
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n";
  x << "  <Grid Name=\"series\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  x.precision(17);
  for (std::size_t n = 0; n < frame_count; ++n) xdmf_frame(x, n);
  x << "  </Grid>\n </Domain>\n</Xdmf>\n";
  return x.str();
}

/// The vertex vectors whose components a frame holds as scalar fields: also written
/// as one (n, 3) dataset each, a Vector attribute that ParaView draws as glyphs
/// without a calculator (XDMF could JOIN the components instead, but meshio's reader
/// does not follow such functions).
constexpr std::array<std::array<const char*, 4>, 3> vertex_vectors{
    {{"velocity", "vx", "vy", "vz"}, {"acceleration", "ax", "ay", "az"}, {"force", "fx", "fy", "fz"}}};

void TimeSeriesWriter::State::write_vectors(const Complex& complex, const std::string& base, Frame& frame) {
  for (const auto& [name, cx, cy, cz] : vertex_vectors) {
    std::vector<const Column*> parts;
    for (const char* c : {cx, cy, cz})
      for (const auto& [d, field] : frame.fields)
        if (d == 0 && field == c && complex.field(0, field).type() == FieldType::float64())
          parts.push_back(&complex.field(0, field));
    if (parts.size() != 3) continue;
    const std::size_t rows = parts[0]->rows();
    std::vector<double> xyz(3 * rows);
    for (std::size_t k = 0; k < 3; ++k) {
      const auto v = parts[k]->values<double>();
      for (std::size_t r = 0; r < rows; ++r) xyz[3 * r + k] = v[r];
    }
    file->write(base + "/vectors/" + name, xyz, {static_cast<hsize_t>(rows), 3});
    frame.vectors.emplace_back(name);
  }
}

/// Frame n as a uniform grid: its time, topology, points and attributes.
void TimeSeriesWriter::State::xdmf_frame(std::ostream& x, std::size_t n) const {
  const std::string h5_name = path.filename().string();
  const Frame& frame = frames[n];
  const TopologyRecord& topo = topologies[frame.topology];
  const std::string base = "/frames/" + std::to_string(n);
  x << "   <Grid Name=\"frame_" << n << "\" GridType=\"Uniform\">\n";
  x << "    <Time Value=\"" << frame.time << "\"/>\n";
  x << "    <Topology TopologyType=\"" << topo.type << "\" NumberOfElements=\"" << topo.elements << "\"";
  if (topo.type == "Polyline") x << " NodesPerElement=\"2\"";
  x << ">\n     "
    << xdmf_data_item(h5_name, "/topologies/" + std::to_string(frame.topology) + "/connectivity", topo.dims,
                      "Int", "8")
    << "\n    </Topology>\n";
  x << "    <Geometry GeometryType=\"XYZ\">\n     "
    << xdmf_data_item(h5_name, base + "/points", {static_cast<hsize_t>(topo.vertices), 3}, "Float", "8")
    << "\n    </Geometry>\n";
  for (const auto& [key, number_type, precision, dims] : frame_attributes[n]) {
    const std::string name = key.substr(key.find('/') + 1);
    const bool node = key.front() == '0';
    const char* kind = dims.size() == 1 ? "Scalar" : (dims[1] == 3 ? "Vector" : "Matrix");
    x << "    <Attribute Name=\"" << xml_escape(name) << "\" AttributeType=\"" << kind << "\" Center=\""
      << (node ? "Node" : "Cell") << "\">\n     "
      << xdmf_data_item(h5_name, base + "/fields/" + key, dims, number_type, precision)
      << "\n    </Attribute>\n";
  }
  for (const std::string& name : frame.vectors)
    x << "    <Attribute Name=\"" << name << "\" AttributeType=\"Vector\" Center=\"Node\">\n     "
      << xdmf_data_item(h5_name, base + "/vectors/" + name, {static_cast<hsize_t>(topo.vertices), 3}, "Float",
                        "8")
      << "\n    </Attribute>\n";
  x << "   </Grid>\n";
}

TimeSeriesWriter::TimeSeriesWriter(const std::filesystem::path& path, TimeSeriesOptions options)
    : state_(std::make_unique<State>(path, std::move(options))) {
  TC_REQUIRE(state_->options.flush_seconds >= 0, ValueError,
             "TimeSeriesWriter: flush_seconds " << state_->options.flush_seconds << " is not >= 0");
  core::AtomicPath::remove_stale(path);
  state_->quiet = std::make_unique<io::QuietErrors>();
  state_->file = std::make_unique<io::File>(io::File::create(state_->h5.temporary(), path.string()));
  state_->file->set_attribute("/", "format", std::string("topocoll-series"));
  state_->file->set_attribute("/", "format_version", std::int64_t{1});
  state_->file->set_attribute("/", "status", std::string("running"));
}

TimeSeriesWriter::~TimeSeriesWriter() {
  if (state_ && !state_->closed && !state_->failed) {
    try {
      close();
    } catch (...) {
      // A destructor must not throw; the temporary file is removed below.
    }
  }
}

std::size_t TimeSeriesWriter::frames() const {
  return state_->frames.size();
}
std::size_t TimeSeriesWriter::topologies() const {
  return state_->topologies.size();
}
const std::filesystem::path& TimeSeriesWriter::path() const {
  return state_->path;
}
std::size_t TimeSeriesWriter::flushed_frames() const {
  return state_->published_frames;
}
std::filesystem::path TimeSeriesWriter::xdmf_path() const {
  return xdmf_path_of(state_->path);
}

void TimeSeriesWriter::write(const Complex& complex, double time) {
  State& s = *state_;
  s.check_frame(complex, time);
  try {
    s.dimension = complex.dimension();
    if (s.frames.empty()) s.file->set_attribute("/", "dimension", static_cast<std::int64_t>(s.dimension));
    auto view = complex.view();
    const std::vector<double> xyz = points_of(complex);
    if (s.last_view.lock() != view) {
      s.write_topology(*view, xyz);
      s.last_view = view;
    }
    s.write_frame(complex, *view, xyz, time);
    if (s.flush_due()) s.publish(false);
  } catch (...) {
    s.failed = true;
    throw;
  }
}

void TimeSeriesWriter::flush() {
  State& s = *state_;
  TC_REQUIRE(!s.closed, IoError, "TimeSeriesWriter::flush: the series '" << s.path.string() << "' is closed");
  TC_REQUIRE(!s.failed, IoError,
             "TimeSeriesWriter::flush: the series '" << s.path.string() << "' had a failed write");
  if (s.published && s.published_frames == s.frames.size()) return;
  try {
    s.publish(false);
  } catch (...) {
    s.failed = true;
    throw;
  }
}

void TimeSeriesWriter::close() {
  State& s = *state_;
  if (s.closed) return;
  if (s.failed) {
    s.closed = true;
    if (s.file) s.file->close();
    s.h5.discard();
    TC_FAIL(IoError, "the series '" << s.path.string() << "' had a failed write: "
                                    << (s.published ? "it holds the " + std::to_string(s.published_frames) +
                                                          " frames flushed before it"
                                                    : std::string("it is discarded")));
  }
  s.closed = true;
  s.publish(true);
  s.quiet.reset();
}

}  // namespace topocoll
