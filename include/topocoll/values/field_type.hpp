#pragma once
// The types a field (one named value per cell of a dimension) can have, and how
// each is laid out in memory. These layouts are the contract with numpy and HDF5.
//
//   type       C++ storage            numpy      per row
//   float64    double                 float64    1
//   int64      std::int64_t           int64      1
//   bool       std::uint8_t (0 or 1)  bool       1
//   symbol     std::int32_t (id)      int32      1   ids index the collection's SymbolTable
//   cell<k>    std::int64_t (id)      int64      1   a k-cell id, -1 for none
//   vec<n>     double[n]              float64    n   2 <= n <= 16, shape (rows, n)
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace topocoll {

enum class FieldKind : std::uint8_t { float64, int64, boolean, symbol, cell, vector };

class FieldType {
 public:
  static constexpr int max_vector_width = 16;

  static FieldType float64() { return FieldType(FieldKind::float64, 1, -1); }
  static FieldType int64() { return FieldType(FieldKind::int64, 1, -1); }
  static FieldType boolean() { return FieldType(FieldKind::boolean, 1, -1); }
  static FieldType symbol() { return FieldType(FieldKind::symbol, 1, -1); }
  /// A reference to a cell of dimension `dim` (0..3).
  static FieldType cell(int dim);
  /// A fixed-size vector of `width` doubles (2..16).
  static FieldType vector(int width);
  /// Parses "float64" | "float" | "int64" | "int" | "bool" | "symbol" | "cell0".."cell3" |
  /// "vec2".."vec16"; throws ValueError otherwise.
  static FieldType parse(std::string_view name);

  FieldKind kind() const { return kind_; }
  /// Components per row (1, or n for vec<n>).
  int width() const { return width_; }
  /// The referenced dimension of a cell field, -1 for the other kinds.
  int cell_dim() const { return cell_dim_; }
  /// Bytes of one component.
  std::size_t component_size() const;
  std::size_t row_size() const { return component_size() * static_cast<std::size_t>(width_); }
  /// The canonical name, accepted by parse().
  std::string name() const;

  friend bool operator==(const FieldType&, const FieldType&) = default;

 private:
  constexpr FieldType(FieldKind kind, int width, int cell_dim)
      : kind_(kind), width_(width), cell_dim_(cell_dim) {}
  FieldKind kind_;
  int width_;
  int cell_dim_;
};

/// The C++ storage type of each kind, for typed access to columns.
template <FieldKind K>
struct Storage;
template <>
struct Storage<FieldKind::float64> {
  using type = double;
};
template <>
struct Storage<FieldKind::int64> {
  using type = std::int64_t;
};
template <>
struct Storage<FieldKind::boolean> {
  using type = std::uint8_t;
};
template <>
struct Storage<FieldKind::symbol> {
  using type = std::int32_t;
};
template <>
struct Storage<FieldKind::cell> {
  using type = std::int64_t;
};
template <>
struct Storage<FieldKind::vector> {
  using type = double;
};

}  // namespace topocoll
