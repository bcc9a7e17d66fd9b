#pragma once
// One field of one dimension: a structure-of-arrays column of `rows` values, plus
// the presence mask that says on which cells the field exists.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <typeinfo>
#include <vector>

#include "topocoll/core/types.hpp"
#include "topocoll/values/field_type.hpp"
#include "topocoll/values/symbol_index.hpp"

namespace topocoll {

/// A zero-initialised, 64-byte-aligned byte buffer. Columns hold theirs through a
/// shared_ptr: a numpy view keeps the buffer it was made from alive, so a column
/// that moves to a new buffer (a topology change) never leaves a dangling view.
class Buffer {
 public:
  explicit Buffer(std::size_t bytes);
  ~Buffer();
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  std::byte* data() { return data_; }
  const std::byte* data() const { return data_; }
  std::size_t size() const { return size_; }

 private:
  std::byte* data_;
  std::size_t size_;
};

class Column {
 public:
  /// A column of `rows` rows; all present (value zero) or all absent.
  Column(std::string name, FieldType type, std::size_t rows, bool present);

  const std::string& name() const { return name_; }
  FieldType type() const { return type_; }
  std::size_t rows() const { return rows_; }

  /// Raw write access: also marks the symbol index stale.
  std::byte* bytes() {
    index_valid_ = false;
    return data_->data();
  }
  const std::byte* bytes() const { return data_->data(); }
  std::byte* row_bytes(std::size_t row) { return bytes() + row * type_.row_size(); }
  const std::byte* row_bytes(std::size_t row) const { return bytes() + row * type_.row_size(); }

  /// Typed access; throws TypeError if T is not this column's storage type.
  template <class T>
  std::span<T> values();
  template <class T>
  std::span<const T> values() const;

  /// The buffer, for read-only export (HDF5).
  const std::shared_ptr<Buffer>& data_buffer() const { return data_; }
  /// The buffer, for zero-copy export that may write (numpy views): marks the
  /// symbol index stale, since writes through it cannot be seen.
  const std::shared_ptr<Buffer>& writable_buffer() {
    index_valid_ = false;
    return data_;
  }
  /// Gives the column buffers of its own where another owner (a numpy view) shares
  /// them, so that a topology change, which moves rows in place, leaves that owner
  /// the values it had. Cost: O(rows) for a shared buffer, else O(1).
  void unshare();
  /// The presence buffer (one byte per row, 0 or 1); created on first request.
  const std::shared_ptr<Buffer>& mask_buffer();

  /// For symbol columns: the cells holding each symbol, rebuilt if stale.
  const SymbolIndex& symbol_index();
  /// Writes a symbol (or, with present = false, removes the value) keeping the
  /// index up to date: the write path of transformations.
  void write_symbol(std::size_t row, std::int32_t id, bool present = true);

  /// For writers that fill many rows at once, possibly from several threads: the
  /// value bytes and the presence bytes (null when every row is present). Marks the
  /// symbol index stale.
  struct RawRows {
    std::byte* values;
    std::uint8_t* present;
  };
  RawRows raw_rows() {
    index_valid_ = false;
    return {data_->data(), mask_ ? reinterpret_cast<std::uint8_t*>(mask_->data()) : nullptr};
  }

  /// True when the field is present on every row (the mask is then not stored).
  bool all_present() const { return !mask_; }
  bool present(std::size_t row) const {
    return !mask_ || std::to_integer<std::uint8_t>(mask_->data()[row]) != 0;
  }
  void set_present(std::size_t row, bool present);
  void set_all_present();
  std::size_t count_present() const;

  /// Grows or shrinks to `rows`; new rows are absent and zero.
  void resize(std::size_t rows);
  /// Rebuilds the column so that new row i holds old row source[i]
  /// (source[i] < 0 makes an absent row). Moves to a fresh buffer.
  void gather(std::span<const Index> source);
  /// Copies row `from` (value and presence) onto row `to`.
  void copy_row(std::size_t from, std::size_t to);
  /// A deep copy with fresh buffers.
  std::unique_ptr<Column> clone() const;

 private:
  void check_storage(FieldKind a, FieldKind b, std::size_t size) const;
  void materialise_mask();

  std::string name_;
  FieldType type_;
  std::size_t rows_;
  std::shared_ptr<Buffer> data_;
  std::shared_ptr<Buffer> mask_;  // null = present on every row
  std::unique_ptr<SymbolIndex> index_;
  bool index_valid_ = false;
};

namespace detail {
template <class T>
struct StorageKinds;
template <>
struct StorageKinds<double> {
  static bool accepts(FieldKind k) { return k == FieldKind::float64 || k == FieldKind::vector; }
};
template <>
struct StorageKinds<std::int64_t> {
  static bool accepts(FieldKind k) { return k == FieldKind::int64 || k == FieldKind::cell; }
};
template <>
struct StorageKinds<std::uint8_t> {
  static bool accepts(FieldKind k) { return k == FieldKind::boolean; }
};
template <>
struct StorageKinds<std::int32_t> {
  static bool accepts(FieldKind k) { return k == FieldKind::symbol; }
};
[[noreturn]] void throw_storage_mismatch(const std::string& column, const FieldType& type,
                                         const char* requested);
}  // namespace detail

template <class T>
std::span<T> Column::values() {
  using U = std::remove_const_t<T>;
  if (!detail::StorageKinds<U>::accepts(type_.kind()))
    detail::throw_storage_mismatch(name_, type_, typeid(U).name());
  if constexpr (!std::is_const_v<T>) index_valid_ = false;
  return {reinterpret_cast<T*>(data_->data()), rows_ * static_cast<std::size_t>(type_.width())};
}

template <class T>
std::span<const T> Column::values() const {
  using U = std::remove_const_t<T>;
  if (!detail::StorageKinds<U>::accepts(type_.kind()))
    detail::throw_storage_mismatch(name_, type_, typeid(U).name());
  return {reinterpret_cast<const T*>(bytes()), rows_ * static_cast<std::size_t>(type_.width())};
}

}  // namespace topocoll
