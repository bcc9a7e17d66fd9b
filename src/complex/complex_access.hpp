#pragma once
// The backend behind a Complex, for the library's own code and white-box tests
// (not part of the public API: no CGAL or backend type is).
#include "complex/backend.hpp"
#include "topocoll/complex/complex.hpp"

namespace topocoll::detail {

struct ComplexAccess {
  static const Backend& backend(const Complex& complex) { return *complex.backend_; }
};

}  // namespace topocoll::detail
