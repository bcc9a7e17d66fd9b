#include "io/hdf5_file.hpp"

#include <algorithm>
#include <limits>
#include <optional>
#include <sstream>

#include "core/check.hpp"
#include "core/utf8.hpp"

namespace topocoll::io {

Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    if (id_ >= 0 && close_) close_(id_);
    id_ = o.id_;
    close_ = o.close_;
    o.id_ = H5I_INVALID_HID;
  }
  return *this;
}

Handle::~Handle() {
  if (id_ >= 0 && close_) close_(id_);
}

QuietErrors::QuietErrors() {
  H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

QuietErrors::~QuietErrors() {
  H5Eset_auto2(H5E_DEFAULT, func_, data_);
}

void File::fail(const std::string& where, const std::string& what) const {
  TC_FAIL(IoError, "'" << label_ << "'" << (where.empty() ? "" : ": " + where) << ": " << what);
}

File File::create(const std::filesystem::path& path, const std::string& label) {
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  // The oldest format that supports everything used here; readable by h5py.
  H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_LATEST);
  hid_t id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get());
  TC_REQUIRE(id >= 0, IoError,
             "cannot create '" << label << "' (is the directory writable and the disk not full?)");
  return File(Handle(id, H5Fclose), label);
}

File File::open(const std::filesystem::path& path, const std::string& label) {
  std::error_code ec;
  TC_REQUIRE(std::filesystem::exists(path, ec), IoError, "cannot open '" << label << "': no such file");
  TC_REQUIRE(H5Fis_hdf5(path.c_str()) > 0, IoError,
             "cannot open '" << label << "': not an HDF5 file (or truncated or unreadable)");
  hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  TC_REQUIRE(id >= 0, IoError, "cannot open '" << label << "' as an HDF5 file (truncated or corrupt?)");
  return File(Handle(id, H5Fclose), label);
}

File File::open_for_append(const std::filesystem::path& path, const std::string& label) {
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_LATEST);
  hid_t id = H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.get());
  TC_REQUIRE(id >= 0, IoError, "cannot open '" << label << "' to add to it");
  return File(Handle(id, H5Fclose), label);
}

void File::close() {
  if (handle_.valid()) {
    H5Fflush(handle_.get(), H5F_SCOPE_GLOBAL);
    handle_ = Handle();
  }
}

void File::ensure_group(const std::string& path) {
  std::string sofar;
  std::stringstream parts(path);
  std::string part;
  while (std::getline(parts, part, '/')) {
    if (part.empty()) continue;
    sofar += "/" + part;
    if (H5Lexists(id(), sofar.c_str(), H5P_DEFAULT) > 0) continue;
    Handle gcpl(H5Pcreate(H5P_GROUP_CREATE), H5Pclose);
    H5Pset_link_creation_order(gcpl.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
    Handle g(H5Gcreate2(id(), sofar.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose);
    if (!g.valid()) fail(sofar, "cannot create the group");
  }
}

namespace {
std::string parent_of(const std::string& path) {
  const auto slash = path.rfind('/');
  return slash == 0 || slash == std::string::npos ? std::string() : path.substr(0, slash);
}
}  // namespace

void File::write_raw(const std::string& path, hid_t mem_type, hid_t file_type, const void* data,
                     std::vector<hsize_t> dims) {
  ensure_group(parent_of(path));
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Handle set(H5Dcreate2(id(), path.c_str(), file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
             H5Dclose);
  if (!set.valid()) fail(path, "cannot create the dataset");
  hsize_t total = 1;
  for (hsize_t d : dims) total *= d;
  if (total > 0 && H5Dwrite(set.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    fail(path, "cannot write the dataset (disk full?)");
}

void File::write(const std::string& path, const std::vector<double>& data, std::vector<hsize_t> dims) {
  write_raw(path, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, data.data(), std::move(dims));
}
void File::write(const std::string& path, const std::vector<std::int64_t>& data, std::vector<hsize_t> dims) {
  write_raw(path, H5T_NATIVE_INT64, H5T_STD_I64LE, data.data(), std::move(dims));
}
void File::write(const std::string& path, const std::vector<std::int32_t>& data, std::vector<hsize_t> dims) {
  write_raw(path, H5T_NATIVE_INT32, H5T_STD_I32LE, data.data(), std::move(dims));
}
void File::write(const std::string& path, const std::vector<std::uint8_t>& data, std::vector<hsize_t> dims) {
  write_raw(path, H5T_NATIVE_UINT8, H5T_STD_U8LE, data.data(), std::move(dims));
}

void File::write_scalar(const std::string& path, std::int64_t value) {
  ensure_group(parent_of(path));
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle set(
      H5Dcreate2(id(), path.c_str(), H5T_STD_I64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
      H5Dclose);
  if (!set.valid() || H5Dwrite(set.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &value) < 0)
    fail(path, "cannot write the dataset");
}

namespace {
/// Variable-length strings: what format version 1 wrote. Reading them follows
/// pointers into HDF5's global heap, which libhdf5 trusts: a corrupted file can crash
/// it there, so they are only read, for the files of that version.
Handle utf8_string_type() {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), H5T_VARIABLE);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  return t;
}

/// Fixed-length strings of `size` bytes, NUL-padded: read as plain bytes, sizes known
/// before any read.
Handle fixed_string_type(std::size_t size) {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.get(), std::max<std::size_t>(size, 1));
  H5Tset_strpad(t.get(), H5T_STR_NULLPAD);
  H5Tset_cset(t.get(), H5T_CSET_UTF8);
  return t;
}

/// Bytes a string table may take: far beyond any symbol table, far below what a
/// corrupted size field could ask for.
constexpr std::size_t max_string_bytes = std::size_t{1} << 30;

/// The string before its NUL padding; nullopt if bytes follow the padding (a NUL inside
/// the string, which a reader stopping at the first NUL would silently cut there).
std::optional<std::string> without_padding(const char* p, std::size_t size) {
  std::size_t n = 0;
  while (n < size && p[n] != '\0') ++n;
  for (std::size_t k = n; k < size; ++k)
    if (p[k] != '\0') return std::nullopt;
  return std::string(p, n);
}
}  // namespace

void File::write_strings(const std::string& path, const std::vector<std::string>& strings) {
  std::size_t width = 1;
  for (const auto& s : strings) width = std::max(width, s.size());
  std::vector<char> bytes(width * strings.size(), '\0');
  for (std::size_t k = 0; k < strings.size(); ++k)
    std::copy(strings[k].begin(), strings[k].end(), &bytes[k * width]);
  Handle t = fixed_string_type(width);
  write_raw(path, t.get(), t.get(), bytes.data(), {strings.size()});
}

void File::set_attribute(const std::string& object, const std::string& name, const std::string& value) {
  Handle t = fixed_string_type(value.size());
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle a(H5Acreate_by_name(id(), object.c_str(), name.c_str(), t.get(), space.get(), H5P_DEFAULT,
                             H5P_DEFAULT, H5P_DEFAULT),
           H5Aclose);
  std::string padded = value;
  padded.resize(std::max<std::size_t>(value.size(), 1), '\0');
  if (!a.valid() || H5Awrite(a.get(), t.get(), padded.data()) < 0)
    fail(object, "cannot write attribute '" + name + "'");
}

void File::set_attribute(const std::string& object, const std::string& name, std::int64_t value) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle a(H5Acreate_by_name(id(), object.c_str(), name.c_str(), H5T_STD_I64LE, space.get(), H5P_DEFAULT,
                             H5P_DEFAULT, H5P_DEFAULT),
           H5Aclose);
  if (!a.valid() || H5Awrite(a.get(), H5T_NATIVE_INT64, &value) < 0)
    fail(object, "cannot write attribute '" + name + "'");
}

void File::set_attribute(const std::string& object, const std::string& name, double value) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle a(H5Acreate_by_name(id(), object.c_str(), name.c_str(), H5T_IEEE_F64LE, space.get(), H5P_DEFAULT,
                             H5P_DEFAULT, H5P_DEFAULT),
           H5Aclose);
  if (!a.valid() || H5Awrite(a.get(), H5T_NATIVE_DOUBLE, &value) < 0)
    fail(object, "cannot write attribute '" + name + "'");
}

bool File::exists(const std::string& path) const {
  std::string sofar;
  std::stringstream parts(path);
  std::string part;
  while (std::getline(parts, part, '/')) {
    if (part.empty()) continue;
    sofar += "/" + part;
    if (H5Lexists(id(), sofar.c_str(), H5P_DEFAULT) <= 0) return false;
    // An external link would make libhdf5 open whatever file it names: a state file
    // is self-contained, so one is refused before it is followed.
    H5L_info_t info;
    if (H5Lget_info(id(), sofar.c_str(), &info, H5P_DEFAULT) < 0) fail(sofar, "unreadable link");
    if (info.type == H5L_TYPE_EXTERNAL || info.type >= H5L_TYPE_UD_MIN)
      fail(sofar, "is a link to another file, which a state file does not hold");
  }
  return true;
}

Handle File::open_dataset(const std::string& path) const {
  if (!exists(path)) fail(path, "missing dataset");
  Handle set(H5Dopen2(id(), path.c_str(), H5P_DEFAULT), H5Dclose);
  if (!set.valid()) fail(path, "not a dataset, or unreadable");
  return set;
}

namespace {
/// How much larger than its stored bytes a chunked dataset may be: compression of
/// real data stays far below; a corrupt shape claiming terabytes goes far beyond.
constexpr hsize_t max_compression = 1024;
}  // namespace

hsize_t File::checked_elements(const std::string& path, const std::vector<hsize_t>& dims,
                               std::size_t element_size) const {
  hsize_t total = 1;
  const hsize_t limit = std::numeric_limits<hsize_t>::max() / std::max<std::size_t>(element_size, 1);
  for (hsize_t d : dims) {
    if (d != 0 && total > limit / d) fail(path, "a shape whose size overflows");
    total *= d;
  }
  return total;
}

void File::check_storage(const Handle& set, const std::string& path, hsize_t bytes, bool exact) const {
  // Checked before anything is allocated for the data: the shape is the file's word,
  // and a corrupt or crafted one could ask for any amount of memory.
  if (bytes == 0) return;
  Handle plist(H5Dget_create_plist(set.get()), H5Pclose);
  if (!plist.valid()) fail(path, "unreadable storage properties");
  if (H5Pget_external_count(plist.get()) > 0)
    fail(path, "keeps its data in external files, which a state file does not hold");
  const H5D_layout_t layout = H5Pget_layout(plist.get());
  if (layout != H5D_CONTIGUOUS && layout != H5D_COMPACT && layout != H5D_CHUNKED)
    fail(path, "has a storage layout this reader does not read (virtual or unknown)");
  const hsize_t stored = H5Dget_storage_size(set.get());
  hsize_t file_size = 0;
  H5Fget_filesize(id(), &file_size);
  if (stored > file_size)
    fail(path, "claims " + std::to_string(stored) + " bytes of data in a file of " +
                   std::to_string(file_size) + " (truncated or corrupt?)");
  const bool fits =
      layout == H5D_CHUNKED ? bytes / max_compression <= stored : (exact ? bytes == stored : bytes <= stored);
  if (!fits)
    fail(path, "its shape needs " + std::to_string(bytes) + " bytes but the file stores " +
                   std::to_string(stored) + " for it (truncated, unwritten or corrupt?)");
}

template <class T>
std::vector<T> File::read_numeric(const std::string& path, std::vector<hsize_t>& dims, H5T_class_t cls,
                                  bool is_signed, hid_t mem_type) const {
  Handle set = open_dataset(path);
  Handle type(H5Dget_type(set.get()), H5Tclose);
  const bool sign_ok = cls != H5T_INTEGER || (H5Tget_sign(type.get()) == H5T_SGN_2) == is_signed;
  if (H5Tget_class(type.get()) != cls || H5Tget_size(type.get()) != sizeof(T) || !sign_ok) {
    const char* expected =
        cls == H5T_FLOAT ? "float64" : (is_signed ? (sizeof(T) == 8 ? "int64" : "int32") : "uint8");
    fail(path, std::string("wrong element type (expected ") + expected + ")");
  }
  Handle space(H5Dget_space(set.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) fail(path, "unreadable shape");
  dims.assign(static_cast<std::size_t>(rank), 0);
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  const hsize_t total = checked_elements(path, dims, sizeof(T));
  check_storage(set, path, total * sizeof(T));
  std::vector<T> out(static_cast<std::size_t>(total));
  if (total > 0 && H5Dread(set.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    fail(path, "cannot read the data (truncated or corrupt file?)");
  return out;
}

std::vector<double> File::read_f64(const std::string& path, std::vector<hsize_t>& dims) const {
  return read_numeric<double>(path, dims, H5T_FLOAT, true, H5T_NATIVE_DOUBLE);
}
std::vector<std::int64_t> File::read_i64(const std::string& path, std::vector<hsize_t>& dims) const {
  return read_numeric<std::int64_t>(path, dims, H5T_INTEGER, true, H5T_NATIVE_INT64);
}
std::vector<std::int32_t> File::read_i32(const std::string& path, std::vector<hsize_t>& dims) const {
  return read_numeric<std::int32_t>(path, dims, H5T_INTEGER, true, H5T_NATIVE_INT32);
}
std::vector<std::uint8_t> File::read_u8(const std::string& path, std::vector<hsize_t>& dims) const {
  return read_numeric<std::uint8_t>(path, dims, H5T_INTEGER, false, H5T_NATIVE_UINT8);
}

std::int64_t File::read_scalar_i64(const std::string& path) const {
  std::vector<hsize_t> dims;
  auto v = read_i64(path, dims);
  if (!dims.empty() || v.size() != 1) fail(path, "expected a scalar");
  return v[0];
}

std::vector<std::string> File::read_strings(const std::string& path) const {
  Handle set = open_dataset(path);
  Handle type(H5Dget_type(set.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_STRING) fail(path, "wrong element type (expected strings)");
  Handle space(H5Dget_space(set.get()), H5Sclose);
  if (H5Sget_simple_extent_ndims(space.get()) != 1) fail(path, "expected a one-dimensional dataset");
  hsize_t n = 0;
  H5Sget_simple_extent_dims(space.get(), &n, nullptr);
  std::vector<std::string> out = H5Tis_variable_str(type.get()) ? read_variable_strings(set, space, path, n)
                                                                : read_fixed_strings(set, type, path, n);
  for (std::size_t k = 0; k < out.size(); ++k)
    if (!detail::is_valid_utf8(out[k])) fail(path, "string " + std::to_string(k) + " is not valid UTF-8");
  return out;
}

std::vector<std::string> File::read_fixed_strings(const Handle& set, const Handle& type,
                                                  const std::string& path, hsize_t n) const {
  const std::size_t width = H5Tget_size(type.get());
  if (width == 0 || n > max_string_bytes / width)
    fail(path,
         std::to_string(n) + " strings of " + std::to_string(width) + " bytes: too large for a string table");
  check_storage(set, path, n * width);
  std::vector<char> bytes(width * static_cast<std::size_t>(n));
  if (n > 0 && H5Dread(set.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()) < 0)
    fail(path, "cannot read the strings");
  std::vector<std::string> out;
  for (std::size_t k = 0; k < n; ++k) {
    auto text = without_padding(&bytes[k * width], width);
    if (!text) fail(path, "string " + std::to_string(k) + " holds a NUL byte before its end");
    out.push_back(std::move(*text));
  }
  return out;
}

std::vector<std::string> File::read_variable_strings(const Handle& set, const Handle& space,
                                                     const std::string& path, hsize_t n) const {
  refuse_variable_strings(path);
  if (n > max_string_bytes / sizeof(char*)) fail(path, "too many strings");
  // Each element is stored as a reference into the global heap, of some bytes: the
  // count is bounded by what is stored, not equal to it.
  check_storage(set, path, n, false);
  std::vector<char*> ptrs(static_cast<std::size_t>(n), nullptr);
  Handle mem = utf8_string_type();
  if (n > 0 && H5Dread(set.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()) < 0)
    fail(path, "cannot read the strings");
  std::vector<std::string> out;
  for (char* p : ptrs) out.emplace_back(p ? p : "");
  if (n > 0) H5Dvlen_reclaim(mem.get(), space.get(), H5P_DEFAULT, ptrs.data());
  return out;
}

void File::refuse_variable_strings(const std::string& where) const {
  if (!variable_strings_)
    fail(where,
         "variable-length strings are not read from this file (only format version 1 has them; "
         "they point into HDF5's global heap, which a damaged file can corrupt)");
}

bool File::has_attribute(const std::string& object, const std::string& name) const {
  const htri_t found = H5Aexists_by_name(id(), object.c_str(), name.c_str(), H5P_DEFAULT);
  // An error is not "absent": a damaged header would otherwise read as a foreign file.
  if (found < 0) fail(object, "cannot read its attributes (looking for '" + name + "'; corrupt file?)");
  return found > 0;
}

std::string File::attribute_string(const std::string& object, const std::string& name) const {
  if (!has_attribute(object, name)) fail(object, "missing attribute '" + name + "'");
  Handle a(H5Aopen_by_name(id(), object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.valid()) fail(object, "cannot open attribute '" + name + "'");
  Handle type(H5Aget_type(a.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_STRING) fail(object, "attribute '" + name + "' is not a string");
  if (H5Tis_variable_str(type.get())) {
    refuse_variable_strings(object + " attribute '" + name + "'");
    char* p = nullptr;
    Handle mem = utf8_string_type();
    if (H5Aread(a.get(), mem.get(), &p) < 0) fail(object, "cannot read attribute '" + name + "'");
    std::string out = p ? p : "";
    H5free_memory(p);
    return out;
  }
  const std::size_t size = H5Tget_size(type.get());
  Handle space(H5Aget_space(a.get()), H5Sclose);
  if (size == 0 || size > (std::size_t{1} << 20) || H5Sget_simple_extent_npoints(space.get()) != 1)
    fail(object, "attribute '" + name + "' is not a string of a sensible size");
  // Read as stored (no character-set conversion): plain bytes into a buffer of that size.
  std::vector<char> bytes(size);
  if (H5Aread(a.get(), type.get(), bytes.data()) < 0) fail(object, "cannot read attribute '" + name + "'");
  auto text = without_padding(bytes.data(), size);
  if (!text) fail(object, "attribute '" + name + "' holds a NUL byte before its end");
  return *text;
}

Handle File::open_scalar_attribute(const std::string& object, const std::string& name, bool integer) const {
  if (!has_attribute(object, name)) fail(object, "missing attribute '" + name + "'");
  Handle a(H5Aopen_by_name(id(), object.c_str(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.valid()) fail(object, "cannot open attribute '" + name + "'");
  Handle type(H5Aget_type(a.get()), H5Tclose);
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_INTEGER && (integer || cls != H5T_FLOAT))
    fail(object, "attribute '" + name + "' is not " + (integer ? "an integer" : "a number"));
  // H5Aread writes every element: an array attribute read into one value would
  // overrun it, so the attribute must hold exactly one.
  Handle space(H5Aget_space(a.get()), H5Sclose);
  if (H5Sget_simple_extent_npoints(space.get()) != 1)
    fail(object, "attribute '" + name + "' is not a single value");
  return a;
}

std::int64_t File::attribute_i64(const std::string& object, const std::string& name) const {
  Handle a = open_scalar_attribute(object, name, true);
  std::int64_t v = 0;
  if (H5Aread(a.get(), H5T_NATIVE_INT64, &v) < 0) fail(object, "cannot read attribute '" + name + "'");
  return v;
}

double File::attribute_f64(const std::string& object, const std::string& name) const {
  Handle a = open_scalar_attribute(object, name, false);
  double v = 0;
  if (H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v) < 0) fail(object, "cannot read attribute '" + name + "'");
  return v;
}

namespace {
herr_t collect_name(hid_t, const char* name, const H5L_info_t*, void* out) {
  static_cast<std::vector<std::string>*>(out)->emplace_back(name);
  return 0;
}
}  // namespace

std::vector<std::string> File::members(const std::string& group) const {
  std::vector<std::string> out;
  if (!exists(group)) return out;
  Handle g(H5Gopen2(id(), group.c_str(), H5P_DEFAULT), H5Gclose);
  if (!g.valid()) fail(group, "not a group");
  hsize_t idx = 0;
  if (H5Literate(g.get(), H5_INDEX_CRT_ORDER, H5_ITER_INC, &idx, collect_name, &out) < 0) {
    out.clear();
    idx = 0;
    if (H5Literate(g.get(), H5_INDEX_NAME, H5_ITER_INC, &idx, collect_name, &out) < 0)
      fail(group, "cannot list the group");
  }
  for (const std::string& name : out)
    if (!detail::is_valid_utf8(name)) fail(group, "has a member whose name is not valid UTF-8");
  return out;
}

}  // namespace topocoll::io
