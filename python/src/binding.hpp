#pragma once
// Shared declarations of the binding files, and the numpy <-> engine contract:
// how each field type appears in numpy (dtype, shape) and how arrays share the
// engine's buffers without copies.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/typing.h>

#include <memory>
#include <span>

#include "caller_lock.hpp"
#include "topocoll/topocoll.hpp"

namespace topocoll::python {

namespace py = pybind11;

// Typed Python containers: the same objects at run time, but the signatures (and so
// the generated stub, python/topocoll/_core.pyi) say what they hold.
using Dict = py::typing::Dict<py::str, py::object>;  ///< dict[str, Any]
/// A renumbering: tuple[NDArray[int64], ...], one array per dimension.
using Renumbered = py::typing::Tuple<py::array_t<std::int64_t>, py::ellipsis>;

void bind_errors(py::module_& m);
void bind_values(py::module_& m);
void bind_complex(py::module_& m);
void bind_io(py::module_& m);
void bind_dynamics(py::module_& m);
void bind_rewrite(py::module_& m);
void bind_patch(py::module_& m);
/// After bind_rewrite and bind_patch: the loop takes compiled transformations and patches.
void bind_loop(py::module_& m);
void bind_scene(py::module_& m);
void bind_lang(py::module_& m);
void bind_render(py::module_& m);

// Shared by bind_rewrite.cpp and bind_patch.cpp (defined in bind_rewrite.cpp).

/// A Python callable f(complex, cells: int64 array) -> bool, called with the GIL.
rewrite::GuardFunction python_guard(py::object fn);
/// Parameter overrides from a dict of Python constants (float, int, bool, CellRef).
std::map<std::string, Value> parameter_values(const Dict& d);
/// Apply options; `progress(n)` gets the steps done since its last call, and is
/// where Ctrl-C is noticed (KeyboardInterrupt).
ApplyOptions python_options(const std::string& strategy, std::int64_t iterations, bool until_fixpoint,
                            std::uint64_t seed, std::int64_t first_step, int threads, const Dict& parameters,
                            py::object progress, std::int64_t every);
/// {"steps", "fixpoint", "applied", "time", "renamed"} ("renamed": renumbering_arrays, or () if
/// no step changed the topology).
Dict result_dict(const ApplyResult& r);

/// `apply(complex, rewriting, options)` for a transformation or a patch, with the GIL
/// released while the engine runs: what the two Python `apply` bindings share.
template <class Compiled>
Dict apply_from_python(Complex& c, const Compiled& rewriting, const std::string& strategy,
                       std::int64_t iterations, bool until_fixpoint, std::uint64_t seed,
                       std::int64_t first_step, int threads, const Dict& parameters, py::object progress,
                       std::int64_t every, std::int64_t max_cells, std::size_t max_bytes) {
  ApplyOptions o = python_options(strategy, iterations, until_fixpoint, seed, first_step, threads, parameters,
                                  std::move(progress), every);
  o.max_cells = max_cells;
  o.max_bytes = max_bytes;
  ApplyResult r;
  {
    py::gil_scoped_release release;
    r = apply(c, rewriting, o);
  }
  return result_dict(r);
}

/// A renumbering (per dimension d, the new id of every old d-cell, -1: removed) as a
/// tuple of int64 arrays, the dtype of cell ids in the Python API (defined in bind_complex.cpp).
Renumbered renumbering_arrays(const Renaming& renaming);

/// The numpy dtype of a field's storage: float64 (float64, vec<n>), int64
/// (int64, cell<k>), bool (bool), int32 (symbol ids).
py::dtype dtype_of(FieldType type);

/// A numpy array over `bytes`, kept alive by `owner` (any shared_ptr).
template <class Owner>
py::array share(py::dtype dtype, std::vector<py::ssize_t> shape, const void* bytes,
                std::shared_ptr<Owner> owner, bool writable = true) {
  auto* holder = new std::shared_ptr<Owner>(std::move(owner));
  py::capsule base(holder, [](void* p) { delete static_cast<std::shared_ptr<Owner>*>(p); });
  py::array a(dtype, shape, {}, bytes, base);
  if (!writable) a.attr("setflags")(py::arg("write") = false);
  return a;
}

/// A column as a numpy view: shape (rows,) or (rows, n) for vec<n>.
py::array column_view(Column& column);

/// A name standing for an interned symbol in Python records (MGS's 'token).
struct SymbolName {
  std::string name;
};

/// True if `o` is an instance of numpy's `kind` ("integer", "floating", "bool_").
bool is_numpy_scalar(py::handle o, const char* kind);
/// A Python int (or numpy integer) as int64; ValueError naming `what` beyond its range.
std::int64_t int64_value(py::handle o, const std::string& what);

/// Conversions between Python objects and record values.
Value to_value(Values& values, py::handle object, const std::string& field);
py::object from_value(const Values& values, const Value& value);

}  // namespace topocoll::python
