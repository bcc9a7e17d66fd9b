#pragma once
// Always-on checks of caller input. The message names the operation and the bad
// argument; the library source location is appended for bug reports.
#include <source_location>
#include <sstream>
#include <string>

#include "topocoll/core/error.hpp"

namespace topocoll::detail {

std::string with_location(const std::string& message, const std::source_location& where);

template <class Error>
[[noreturn]] void raise(const std::string& message,
                        const std::source_location& where = std::source_location::current()) {
  throw Error(with_location(message, where));
}

}  // namespace topocoll::detail

// TC_REQUIRE(condition, ErrorType, message << parts): throws ErrorType when the
// condition is false; the message stream is only evaluated on failure.
#define TC_REQUIRE(condition, ErrorType, message_stream)          \
  do {                                                            \
    if (!(condition)) {                                           \
      std::ostringstream tc_require_os_;                          \
      tc_require_os_ << message_stream;                           \
      ::topocoll::detail::raise<ErrorType>(tc_require_os_.str()); \
    }                                                             \
  } while (false)

#define TC_FAIL(ErrorType, message_stream) TC_REQUIRE(false, ErrorType, message_stream)
