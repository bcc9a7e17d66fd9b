#pragma once
// A thin RAII layer over the HDF5 C API: handles that close themselves, typed
// reads that check the dataset's class, size and rank, and errors that name the
// file and the dataset. HDF5's own error printing is silenced while it runs.
#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace topocoll::io {

class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle();
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_ = H5I_INVALID_HID;
  herr_t (*close_)(hid_t) = nullptr;
};

/// Turns HDF5's automatic error stack printing off for its lifetime.
class QuietErrors {
 public:
  QuietErrors();
  ~QuietErrors();

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

/// An open file; every error names `label` (the path the user gave).
class File {
 public:
  static File create(const std::filesystem::path& path, const std::string& label);
  static File open(const std::filesystem::path& path, const std::string& label);
  /// Opens a file this library wrote, to add to it.
  static File open_for_append(const std::filesystem::path& path, const std::string& label);
  hid_t id() const { return handle_.get(); }
  const std::string& label() const { return label_; }
  void close();
  /// Whether variable-length strings may be read (format version 1's). Reading one
  /// follows HDF5's global heap, which libhdf5 trusts; files of later versions hold
  /// fixed-length strings only, so a variable-length one there is refused unread.
  void allow_variable_strings(bool allowed) { variable_strings_ = allowed; }

  // -- Writing (groups are created with their parents, tracking creation order) --
  void write(const std::string& path, const std::vector<double>& data, std::vector<hsize_t> dims);
  void write(const std::string& path, const std::vector<std::int64_t>& data, std::vector<hsize_t> dims);
  void write(const std::string& path, const std::vector<std::int32_t>& data, std::vector<hsize_t> dims);
  void write(const std::string& path, const std::vector<std::uint8_t>& data, std::vector<hsize_t> dims);
  void write_raw(const std::string& path, hid_t mem_type, hid_t file_type, const void* data,
                 std::vector<hsize_t> dims);
  void write_strings(const std::string& path, const std::vector<std::string>& strings);
  void write_scalar(const std::string& path, std::int64_t value);
  void set_attribute(const std::string& object, const std::string& name, const std::string& value);
  void set_attribute(const std::string& object, const std::string& name, std::int64_t value);
  void set_attribute(const std::string& object, const std::string& name, double value);
  void ensure_group(const std::string& path);

  // -- Reading (each checks the dataset and throws IoError naming it) ----------
  bool exists(const std::string& path) const;
  std::vector<double> read_f64(const std::string& path, std::vector<hsize_t>& dims) const;
  std::vector<std::int64_t> read_i64(const std::string& path, std::vector<hsize_t>& dims) const;
  std::vector<std::int32_t> read_i32(const std::string& path, std::vector<hsize_t>& dims) const;
  std::vector<std::uint8_t> read_u8(const std::string& path, std::vector<hsize_t>& dims) const;
  std::vector<std::string> read_strings(const std::string& path) const;
  std::int64_t read_scalar_i64(const std::string& path) const;
  std::string attribute_string(const std::string& object, const std::string& name) const;
  std::int64_t attribute_i64(const std::string& object, const std::string& name) const;
  double attribute_f64(const std::string& object, const std::string& name) const;
  bool has_attribute(const std::string& object, const std::string& name) const;
  /// Members of a group, in creation order when it was tracked, else by name.
  std::vector<std::string> members(const std::string& group) const;

  [[noreturn]] void fail(const std::string& where, const std::string& what) const;

 private:
  File(Handle h, std::string label) : handle_(std::move(h)), label_(std::move(label)) {}
  void refuse_variable_strings(const std::string& where) const;
  bool variable_strings_ = false;
  Handle open_dataset(const std::string& path) const;
  Handle open_scalar_attribute(const std::string& object, const std::string& name, bool integer) const;
  hsize_t checked_elements(const std::string& path, const std::vector<hsize_t>& dims,
                           std::size_t element_size) const;
  /// Refuses a dataset whose shape (`bytes` of data: exactly, or at least when not
  /// `exact`) the file's stored bytes cannot hold, before anything is allocated for it.
  void check_storage(const Handle& set, const std::string& path, hsize_t bytes, bool exact = true) const;
  std::vector<std::string> read_fixed_strings(const Handle& set, const Handle& type, const std::string& path,
                                              hsize_t n) const;
  std::vector<std::string> read_variable_strings(const Handle& set, const Handle& space,
                                                 const std::string& path, hsize_t n) const;
  template <class T>
  std::vector<T> read_numeric(const std::string& path, std::vector<hsize_t>& dims, H5T_class_t cls,
                              bool is_signed, hid_t mem_type) const;

  Handle handle_;
  std::string label_;
};

}  // namespace topocoll::io
