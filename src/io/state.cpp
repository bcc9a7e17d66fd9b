#include "topocoll/io/state.hpp"

#include <cmath>
#include <cstring>
#include <limits>

#include "core/atomic_path.hpp"
#include "core/check.hpp"
#include "io/hdf5_file.hpp"

namespace topocoll {

namespace {

constexpr const char* position_names[3] = {"px", "py", "pz"};

std::string cells_path(int d) {
  return "/cells/" + std::to_string(d);
}
std::string field_path(int d, const std::string& name) {
  return "/fields/" + std::to_string(d) + "/" + name;
}
std::string presence_path(int d, const std::string& name) {
  return "/presence/" + std::to_string(d) + "/" + name;
}

template <class T>
std::vector<T> column_copy(const Column& column) {
  auto v = column.values<T>();
  return std::vector<T>(v.begin(), v.end());
}

void write_column(io::File& file, int d, const Column& column) {
  const std::string path = field_path(d, column.name());
  const hsize_t rows = column.rows();
  const FieldType type = column.type();
  switch (type.kind()) {
    case FieldKind::float64:
      file.write(path, column_copy<double>(column), {rows});
      break;
    case FieldKind::vector:
      file.write(path, column_copy<double>(column), {rows, static_cast<hsize_t>(type.width())});
      break;
    case FieldKind::int64:
    case FieldKind::cell:
      file.write(path, column_copy<std::int64_t>(column), {rows});
      break;
    case FieldKind::boolean:
      file.write(path, column_copy<std::uint8_t>(column), {rows});
      break;
    case FieldKind::symbol:
      file.write(path, column_copy<std::int32_t>(column), {rows});
      break;
  }
  file.set_attribute(path, "type", type.name());
  if (!column.all_present()) {
    std::vector<std::uint8_t> mask(rows);
    for (std::size_t r = 0; r < rows; ++r) mask[r] = column.present(r) ? 1 : 0;
    file.write(presence_path(d, column.name()), mask, {rows});
  }
}

void write_state(io::File& file, const Complex& complex) {
  const int D = complex.dimension();
  file.set_attribute("/", "format", std::string("topocoll"));
  file.set_attribute("/", "format_version", state_format_version);
  file.set_attribute("/", "dimension", static_cast<std::int64_t>(D));
  file.set_attribute("/", "embedding_dimension", static_cast<std::int64_t>(complex.embedding_dimension()));
  auto view = complex.view();
  file.write_scalar(cells_path(0) + "/count", view->count(0));
  for (int d = 1; d <= D; ++d) {
    const Csr& f = view->faces(d);
    file.write(cells_path(d) + "/faces_offsets", f.offsets, {f.offsets.size()});
    file.write(cells_path(d) + "/faces", std::vector<std::int64_t>(f.indices.begin(), f.indices.end()),
               {f.indices.size()});
  }
  const Values& values = complex.values();
  file.write_strings("/symbols", values.symbols().names());
  file.ensure_group("/records");
  for (const RecordType& t : values.record_types().all()) {
    std::vector<std::string> names, types;
    for (const auto& [n, ft] : t.fields) {
      names.push_back(n);
      types.push_back(ft.name());
    }
    file.write_strings("/records/" + t.name + "/fields", names);
    file.write_strings("/records/" + t.name + "/types", types);
  }
  for (int d = 0; d <= D; ++d) {
    file.ensure_group("/fields/" + std::to_string(d));
    for (const auto& column : values.table(d).columns()) {
      write_column(file, d, *column);
      const FieldPolicy policy = values.policy(d, *column);
      const std::string path = field_path(d, column->name());
      file.set_attribute(path, "merge", std::string(name(policy.merge)));
      file.set_attribute(path, "split", std::string(name(policy.split)));
    }
  }
}

Csr read_csr(const io::File& file, int d, std::int64_t rows_below) {
  std::vector<hsize_t> dims;
  Csr csr;
  const std::string base = cells_path(d);
  csr.offsets = file.read_i64(base + "/faces_offsets", dims);
  if (dims.size() != 1 || dims[0] < 1)
    file.fail(base + "/faces_offsets", "expected a one-dimensional array of n+1 offsets");
  const auto faces = file.read_i64(base + "/faces", dims);
  if (dims.size() != 1) file.fail(base + "/faces", "expected a one-dimensional array");
  if (csr.offsets.front() != 0 || csr.offsets.back() != static_cast<std::int64_t>(faces.size()))
    file.fail(base + "/faces_offsets",
              "the offsets do not frame /faces (first must be 0, last " + std::to_string(faces.size()) + ")");
  for (std::size_t i = 0; i + 1 < csr.offsets.size(); ++i)
    if (csr.offsets[i + 1] < csr.offsets[i])
      file.fail(base + "/faces_offsets", "offsets decrease at row " + std::to_string(i));
  csr.indices.reserve(faces.size());
  for (std::int64_t x : faces) {
    if (x < 0 || x >= std::min<std::int64_t>(rows_below, std::numeric_limits<Index>::max()))
      file.fail(base + "/faces",
                "lists cell " + std::to_string(x) + ", out of range 0.." + std::to_string(rows_below));
    csr.indices.push_back(static_cast<Index>(x));
  }
  return csr;
}

void check_csr_range(const io::File& file, int d, const Csr& csr, std::int64_t rows_below) {
  for (Index x : csr.indices)
    if (x >= rows_below)
      file.fail(cells_path(d) + "/faces",
                "lists cell " + std::to_string(x) + ", out of range 0.." + std::to_string(rows_below));
}

FieldType read_field_type(const io::File& file, const std::string& path) {
  try {
    return FieldType::parse(file.attribute_string(path, "type"));
  } catch (const ValueError& e) {
    file.fail(path, e.what());
  }
}

/// One field's dataset as read: where it is, what it must hold, and which rows are present.
struct FieldSource {
  const io::File& file;
  std::string path;
  int d;
  FieldType type;
  hsize_t rows;
  std::vector<std::uint8_t> mask;  // empty: present everywhere

  bool present(std::size_t r) const { return mask.empty() || mask[r] != 0; }
  void check_shape(const std::vector<hsize_t>& dims, const std::vector<hsize_t>& expected) const {
    if (dims != expected)
      file.fail(path, "has the wrong shape for " + std::to_string(rows) + " " + std::to_string(d) +
                          "-cells of type " + type.name());
  }
};

/// The presence mask of a field (empty if the file has none: present everywhere).
std::vector<std::uint8_t> read_presence(const io::File& file, int d, const std::string& name, hsize_t rows) {
  std::vector<std::uint8_t> mask;
  const std::string mask_path = presence_path(d, name);
  if (file.exists(mask_path)) {
    std::vector<hsize_t> dims;
    mask = file.read_u8(mask_path, dims);
    if (dims != std::vector<hsize_t>{rows}) file.fail(mask_path, "has the wrong shape");
    for (std::uint8_t m : mask)
      if (m > 1) file.fail(mask_path, "holds a mask value that is neither 0 nor 1");
  }
  return mask;
}

void check_cell_references(const FieldSource& src, const std::vector<std::int64_t>& data,
                           const Counts& counts) {
  const int cell_dim = src.type.cell_dim();
  for (std::size_t r = 0; r < data.size(); ++r)
    if (src.present(r) && (data[r] < -1 || data[r] >= counts[cell_dim]))
      src.file.fail(src.path, "holds cell reference " + std::to_string(data[r]) +
                                  ", out of range for dimension " + std::to_string(cell_dim));
}

void check_booleans(const FieldSource& src, const std::vector<std::uint8_t>& data) {
  for (std::uint8_t b : data)
    if (b > 1) src.file.fail(src.path, "holds a bool that is neither 0 nor 1");
}

void check_symbols(const FieldSource& src, const std::vector<std::int32_t>& data, std::size_t symbols) {
  for (std::size_t r = 0; r < data.size(); ++r)
    if (src.present(r) && (data[r] < 0 || static_cast<std::size_t>(data[r]) >= symbols))
      src.file.fail(src.path, "holds symbol id " + std::to_string(data[r]) + ", which is not in /symbols");
}

/// Reads the dataset into the column, checking its shape and, for references, bools
/// and symbols, its values.
void read_values(const FieldSource& src, Column& column, const Counts& counts, std::size_t symbols) {
  std::vector<hsize_t> dims;
  auto copy_in = [&](const auto& data) {
    // An empty column may have no buffer, and memcpy's pointers must not be null.
    if (!data.empty()) std::memcpy(column.bytes(), data.data(), data.size() * sizeof(data[0]));
  };
  switch (src.type.kind()) {
    case FieldKind::float64: {
      auto data = src.file.read_f64(src.path, dims);
      src.check_shape(dims, {src.rows});
      copy_in(data);
      break;
    }
    case FieldKind::vector: {
      auto data = src.file.read_f64(src.path, dims);
      src.check_shape(dims, {src.rows, static_cast<hsize_t>(src.type.width())});
      copy_in(data);
      break;
    }
    case FieldKind::int64:
    case FieldKind::cell: {
      auto data = src.file.read_i64(src.path, dims);
      src.check_shape(dims, {src.rows});
      if (src.type.kind() == FieldKind::cell) check_cell_references(src, data, counts);
      copy_in(data);
      break;
    }
    case FieldKind::boolean: {
      auto data = src.file.read_u8(src.path, dims);
      src.check_shape(dims, {src.rows});
      check_booleans(src, data);
      copy_in(data);
      break;
    }
    case FieldKind::symbol: {
      auto data = src.file.read_i32(src.path, dims);
      src.check_shape(dims, {src.rows});
      check_symbols(src, data, symbols);
      copy_in(data);
      break;
    }
  }
}

/// The merge and split rules saved with the field, else the defaults of its type.
FieldPolicy read_policy(const io::File& file, const std::string& path, FieldType type) {
  try {
    FieldPolicy policy = default_policy(type);
    if (file.has_attribute(path, "merge"))
      policy.merge = parse_merge_rule(file.attribute_string(path, "merge"));
    if (file.has_attribute(path, "split"))
      policy.split = parse_split_rule(file.attribute_string(path, "split"));
    return policy;
  } catch (const ValueError& e) {
    file.fail(path, e.what());
  }
}

void read_field(const io::File& file, Values& values, int d, const std::string& name, const Counts& counts) {
  const std::string path = field_path(d, name);
  const FieldType type = read_field_type(file, path);
  const auto rows = static_cast<hsize_t>(counts[d]);
  const FieldSource src{file, path, d, type, rows, read_presence(file, d, name, rows)};
  Column& column = values.table(d).add(name, type, true);
  read_values(src, column, counts, values.symbols().size());
  for (std::size_t r = 0; r < src.mask.size(); ++r) column.set_present(r, src.mask[r] != 0);
  values.set_policy(d, name, read_policy(file, path, type));
}

/// Checks the root attributes; returns the dimension and the embedding dimension.
std::pair<int, int> read_header(io::File& file) {
  // The version first (an integer): it says whether the strings may be variable-length.
  if (!file.has_attribute("/", "format") || !file.has_attribute("/", "format_version"))
    file.fail("/", "not a topocoll state file (no root attributes 'format' and 'format_version')");
  const std::int64_t version = file.attribute_i64("/", "format_version");
  if (version != 1 && version != state_format_version)
    file.fail("/", "format_version " + std::to_string(version) +
                       " is not supported (this build reads versions 1 and " +
                       std::to_string(state_format_version) + ")");
  file.allow_variable_strings(version == 1);
  if (file.attribute_string("/", "format") != "topocoll")
    file.fail("/", "not a topocoll state file (root attribute 'format' is not \"topocoll\")");
  const std::int64_t D = file.attribute_i64("/", "dimension");
  if (D < 1 || D > 3) file.fail("/", "dimension " + std::to_string(D) + " is not 1, 2 or 3");
  const std::int64_t E = file.attribute_i64("/", "embedding_dimension");
  if (E < 0 || E > 3) file.fail("/", "embedding_dimension " + std::to_string(E) + " is not in 0..3");
  return {static_cast<int>(D), static_cast<int>(E)};
}

/// Vertices of a 1-complex on no edge and without positions, which the file holds
/// nothing for but the count: a few are plausible, 2^31 a corrupt count to refuse
/// before the complex is sized by it.
constexpr std::size_t max_bare_vertices = std::size_t{1} << 20;

/// The vertex count, refused before anything is sized by it when the file cannot back
/// it: ids are 32-bit; above dimension 1 every vertex is on an edge; in dimension 1,
/// the positions (read next) back it, else the edges and a few bare vertices.
std::int64_t read_vertex_count(const io::File& file, int D, int E, const Csr& edges) {
  const std::string path = cells_path(0) + "/count";
  const std::int64_t n = file.read_scalar_i64(path);
  if (n < 0) file.fail(path, "negative vertex count " + std::to_string(n));
  if (n >= std::numeric_limits<Index>::max())
    file.fail(path, std::to_string(n) + " vertices: more than cell ids can number");
  const auto count = static_cast<std::size_t>(n);
  if (D >= 2 && count > edges.nnz())
    file.fail(path, std::to_string(n) + " vertices, but the edges name only " + std::to_string(edges.nnz()) +
                        " vertex places (every vertex of a " + std::to_string(D) + "-complex is on an edge)");
  if (D == 1 && E == 0 && count > edges.nnz() + max_bare_vertices)
    file.fail(path, std::to_string(n) +
                        " vertices with no positions, most on no edge: the file does not hold them");
  return n;
}

IncidenceData read_incidence(const io::File& file, int D, int E) {
  IncidenceData in;
  in.dimension = D;
  // The edges first, with the ids they list range-checked once the count is known.
  const std::int64_t unchecked = std::numeric_limits<std::int64_t>::max();
  in.faces[1] = read_csr(file, 1, unchecked);
  in.vertices = read_vertex_count(file, D, E, in.faces[1]);
  check_csr_range(file, 1, in.faces[1], in.vertices);
  for (int d = 2; d <= D; ++d) in.faces[d] = read_csr(file, d, in.count(d - 1));
  return in;
}

/// The vertex positions, interleaved (E per vertex), as Complex::from_incidence takes them.
std::vector<double> read_positions(const io::File& file, std::size_t n0, int E) {
  std::vector<double> positions;
  for (int k = 0; k < E; ++k) {
    std::vector<hsize_t> dims;
    const std::string path = field_path(0, position_names[k]);
    auto p = file.read_f64(path, dims);
    if (dims != std::vector<hsize_t>{n0})
      file.fail(path, "expected " + std::to_string(n0) + " vertex positions");
    for (std::size_t v = 0; v < n0; ++v)
      if (!std::isfinite(p[v]))
        file.fail(path, "the position of vertex " + std::to_string(v) + " is not finite (" +
                            std::to_string(p[v]) + ")");
    // Sized only once a dataset of n0 rows has been read: n0 is then backed by data.
    if (k == 0) positions.resize(n0 * static_cast<std::size_t>(E));
    for (std::size_t v = 0; v < n0; ++v)
      positions[v * static_cast<std::size_t>(E) + static_cast<std::size_t>(k)] = p[v];
  }
  return positions;
}

/// The complex the cells describe; a file whose cells do not form one fails at /cells.
Complex build_complex(const io::File& file, const IncidenceData& in, const std::vector<double>& positions,
                      int E) {
  Complex complex = [&] {
    try {
      return Complex::from_incidence(in, positions, E);
    } catch (const ValueError& e) {
      file.fail("/cells", e.what());
    } catch (const IndexError& e) {
      file.fail("/cells", e.what());
    }
  }();
  const Counts counts = complex.counts();
  for (int d = 0; d <= in.dimension; ++d)
    if (counts[d] != in.count(d)) file.fail(cells_path(d), "the cells do not form the complex they describe");
  return complex;
}

void read_symbols(const io::File& file, Values& values) {
  for (const std::string& s : file.read_strings("/symbols")) {
    if (values.symbols().find(s)) file.fail("/symbols", "symbol '" + s + "' appears twice");
    try {
      values.symbols().intern(s);
    } catch (const ValueError& e) {
      file.fail("/symbols", e.what());
    }
  }
}

void read_record_types(const io::File& file, Values& values) {
  for (const std::string& name : file.members("/records")) {
    const auto names = file.read_strings("/records/" + name + "/fields");
    const auto types = file.read_strings("/records/" + name + "/types");
    if (names.size() != types.size()) file.fail("/records/" + name, "fields and types differ in length");
    RecordType t{name, {}};
    try {
      for (std::size_t i = 0; i < names.size(); ++i)
        t.fields.emplace_back(names[i], FieldType::parse(types[i]));
      values.record_types().declare(std::move(t));
    } catch (const ValueError& e) {
      file.fail("/records/" + name, e.what());
    }
  }
}

void read_fields(const io::File& file, Values& values, int D, const Counts& counts) {
  for (int d = 0; d <= D; ++d)
    for (const std::string& name : file.members("/fields/" + std::to_string(d))) {
      try {
        read_field(file, values, d, name, counts);
      } catch (const ValueError& e) {
        file.fail(field_path(d, name), e.what());
      }
    }
}

Complex read_state(io::File& file) {
  const auto [D, E] = read_header(file);
  const IncidenceData in = read_incidence(file, D, E);
  const std::vector<double> positions = read_positions(file, static_cast<std::size_t>(in.vertices), E);
  Complex complex = build_complex(file, in, positions, E);
  Values& values = complex.values();
  read_symbols(file, values);
  read_record_types(file, values);
  read_fields(file, values, D, complex.counts());
  return complex;
}

}  // namespace

void save(const Complex& complex, const std::filesystem::path& path) {
  io::QuietErrors quiet;
  core::AtomicPath target(path);
  {
    io::File file = io::File::create(target.temporary(), path.string());
    write_state(file, complex);
    file.close();
  }
  target.commit();
}

Complex load(const std::filesystem::path& path) {
  io::QuietErrors quiet;
  io::File file = io::File::open(path, path.string());
  return read_state(file);
}

}  // namespace topocoll
