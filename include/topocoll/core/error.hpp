#pragma once
// The exceptions topocoll throws. Every check of caller input throws one of these
// (never aborts), so a bad argument can never take down a host process such as a
// Python interpreter. The Python binding maps them one to one:
//   ValueError -> ValueError, IndexError -> IndexError, KeyError -> KeyError,
//   TypeError -> topocoll.FieldTypeError (a TypeError and a ValueError),
//   IoError -> OSError, NumericalError -> FloatingPointError,
//   RenderError -> topocoll.RenderError (a RuntimeError).
#include <stdexcept>
#include <string>

namespace topocoll {

/// A parameter or input is invalid (size, NaN, malformed description, ...).
class ValueError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// A value of the wrong type (e.g. writing an int64 into a float64 field).
class TypeError : public ValueError {
 public:
  using ValueError::ValueError;
};

/// A cell id or index outside its valid range (or stale after a topology change).
class IndexError : public std::out_of_range {
 public:
  using std::out_of_range::out_of_range;
};

/// A name that does not exist (field, record type, symbol, dataset).
class KeyError : public std::out_of_range {
 public:
  using std::out_of_range::out_of_range;
};

/// A file that cannot be read or written, or whose contents are not valid.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Off-screen rendering is not available (no OSMesa, no EGL on the machine) or the
/// GL failed; the message names what to install or what the GL reported.
class RenderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A computation produced a non-finite value.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A step would grow the complex past a cap on its cells or bytes (ApplyOptions);
/// the complex is left as it was before the step.
class ResourceError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An operation that would leave the complex in a state the combinatorial map
/// cannot represent (non-manifold, non-orientable); the complex is left unchanged.
class TopologyError : public ValueError {
 public:
  using ValueError::ValueError;
};

}  // namespace topocoll
