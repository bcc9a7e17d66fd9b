#include "topocoll/values/field_type.hpp"

#include <charconv>

#include "core/check.hpp"

namespace topocoll {

FieldType FieldType::cell(int dim) {
  TC_REQUIRE(dim >= 0 && dim <= 3, ValueError, "FieldType::cell: dimension " << dim << " is not in 0..3");
  return FieldType(FieldKind::cell, 1, dim);
}

FieldType FieldType::vector(int width) {
  TC_REQUIRE(width >= 2 && width <= max_vector_width, ValueError,
             "FieldType::vector: width " << width << " is not in 2.." << max_vector_width);
  return FieldType(FieldKind::vector, width, -1);
}

namespace {
bool parse_suffix(std::string_view text, std::string_view prefix, int& number) {
  if (text.substr(0, prefix.size()) != prefix) return false;
  text.remove_prefix(prefix.size());
  if (!text.empty() && text.front() == ':') text.remove_prefix(1);
  if (text.empty()) return false;
  auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), number);
  return error == std::errc() && end == text.data() + text.size();
}
}  // namespace

FieldType FieldType::parse(std::string_view name) {
  if (name == "float64" || name == "float" || name == "f8") return float64();
  if (name == "int64" || name == "int" || name == "i8") return int64();
  if (name == "bool") return boolean();
  if (name == "symbol") return symbol();
  int number = 0;
  if (parse_suffix(name, "cell", number)) return cell(number);
  if (parse_suffix(name, "vec", number)) return vector(number);
  TC_FAIL(ValueError, "unknown field type '" << name
                                             << "' (expected float64, int64, bool, symbol, cell0..cell3 "
                                                "or vec2..vec16)");
}

std::size_t FieldType::component_size() const {
  switch (kind_) {
    case FieldKind::float64:
    case FieldKind::int64:
    case FieldKind::cell:
    case FieldKind::vector:
      return 8;
    case FieldKind::symbol:
      return 4;
    case FieldKind::boolean:
      return 1;
  }
  return 8;
}

std::string FieldType::name() const {
  switch (kind_) {
    case FieldKind::float64:
      return "float64";
    case FieldKind::int64:
      return "int64";
    case FieldKind::boolean:
      return "bool";
    case FieldKind::symbol:
      return "symbol";
    case FieldKind::cell:
      return "cell" + std::to_string(cell_dim_);
    case FieldKind::vector:
      return "vec" + std::to_string(width_);
  }
  return "?";
}

}  // namespace topocoll
