#include "core/check.hpp"

#include <string_view>

namespace topocoll::detail {

std::string with_location(const std::string& message, const std::source_location& where) {
  std::string_view file = where.file_name();
  // Keep the path from the source tree's src/ on, not the build machine's layout.
  if (auto pos = file.rfind("/src/"); pos != std::string_view::npos) file.remove_prefix(pos + 1);
  return message + " [" + std::string(file) + ":" + std::to_string(where.line()) + "]";
}

}  // namespace topocoll::detail
