#include "binding.hpp"

namespace topocoll::python {

py::dtype dtype_of(FieldType type) {
  switch (type.kind()) {
    case FieldKind::float64:
    case FieldKind::vector:
      return py::dtype::of<double>();
    case FieldKind::int64:
    case FieldKind::cell:
      return py::dtype::of<std::int64_t>();
    case FieldKind::boolean:
      return py::dtype::of<bool>();
    case FieldKind::symbol:
      return py::dtype::of<std::int32_t>();
  }
  return py::dtype::of<double>();
}

py::array column_view(Column& column) {
  std::vector<py::ssize_t> shape{static_cast<py::ssize_t>(column.rows())};
  if (column.type().kind() == FieldKind::vector) shape.push_back(column.type().width());
  return share(dtype_of(column.type()), shape, column.writable_buffer()->data(), column.writable_buffer());
}

bool is_numpy_scalar(py::handle o, const char* kind) {
  return py::isinstance(o, py::module_::import("numpy").attr(kind));
}

std::int64_t int64_value(py::handle o, const std::string& what) {
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(o.ptr(), &overflow);
  // An int beyond int64 must not reach pybind11's caster: its cast_error arrives as a
  // RuntimeError that names neither the field nor the value.
  if (overflow != 0)
    throw ValueError(what + ": " + py::str(o).cast<std::string>() + " is outside the int64 range");
  if (v == -1 && PyErr_Occurred()) throw py::error_already_set();
  return static_cast<std::int64_t>(v);
}

namespace {

bool is_number(py::handle o) {
  return py::isinstance<py::float_>(o) || py::isinstance<py::int_>(o) || is_numpy_scalar(o, "floating") ||
         is_numpy_scalar(o, "integer");
}

std::string type_name(py::handle o) {
  return py::str(py::type::of(o).attr("__name__")).cast<std::string>();
}

/// A vec<n> value: every element must be a number (a nested list or a string would
/// otherwise fail in pybind11's caster as an anonymous RuntimeError).
std::vector<double> floats_value(py::handle o, const std::string& field) {
  std::vector<double> out;
  for (py::handle x : o) {
    if (!is_number(x))
      throw TypeError("field '" + field + "': element " + std::to_string(out.size()) +
                      " of the sequence is a Python " + type_name(x) + ", not a number");
    out.push_back(x.cast<double>());
  }
  return out;
}

}  // namespace

Value to_value(Values& values, py::handle o, const std::string& field) {
  if (py::isinstance<py::bool_>(o) || is_numpy_scalar(o, "bool_")) return o.cast<bool>();
  if (py::isinstance<SymbolName>(o)) return values.symbols().intern(o.cast<const SymbolName&>().name);
  if (py::isinstance<CellRef>(o)) return o.cast<CellRef>();
  if (py::isinstance<py::int_>(o) || is_numpy_scalar(o, "integer"))
    return int64_value(o, "field '" + field + "'");
  if (py::isinstance<py::float_>(o) || is_numpy_scalar(o, "floating")) return o.cast<double>();
  if (py::isinstance<py::sequence>(o) && !py::isinstance<py::str>(o)) return floats_value(o, field);
  throw TypeError("field '" + field + "': cannot store a Python " + type_name(o) +
                  " (use float, int, bool, topocoll.Symbol, topocoll.CellRef or a sequence of floats)");
}

py::object from_value(const Values& values, const Value& value) {
  struct Visitor {
    const Values& values;
    py::object operator()(double v) const { return py::float_(v); }
    py::object operator()(std::int64_t v) const { return py::int_(v); }
    py::object operator()(bool v) const { return py::bool_(v); }
    py::object operator()(Symbol s) const { return py::cast(SymbolName{values.symbols().name(s)}); }
    py::object operator()(const CellRef& r) const { return py::cast(r); }
    py::object operator()(const std::vector<double>& v) const { return py::tuple(py::cast(v)); }
  };
  return std::visit(Visitor{values}, value);
}

void bind_values(py::module_& m) {
  py::class_<SymbolName>(m, "Symbol", "An interned symbol, MGS's 'name.")
      .def(py::init<std::string>(), py::arg("name"))
      .def_readonly("name", &SymbolName::name)
      .def("__eq__",
           [](const SymbolName& a, py::handle b) {
             return py::isinstance<SymbolName>(b) && a.name == b.cast<const SymbolName&>().name;
           })
      .def("__hash__", [](const SymbolName& s) { return py::hash(py::str(s.name)); })
      .def("__repr__", [](const SymbolName& s) { return "Symbol('" + s.name + "')"; });
  py::class_<CellRef>(m, "CellRef", "A reference to a cell: its dimension and id (-1: none).")
      .def(py::init<int, CellId>(), py::arg("dim"), py::arg("id"))
      .def_readonly("dim", &CellRef::dim)
      .def_readonly("id", &CellRef::id)
      .def("__eq__", [](const CellRef& a,
                        py::handle b) { return py::isinstance<CellRef>(b) && a == b.cast<CellRef>(); })
      .def("__hash__", [](const CellRef& r) { return py::hash(py::make_tuple(r.dim, r.id)); })
      .def("__repr__", [](const CellRef& r) {
        return "CellRef(" + std::to_string(r.dim) + ", " + std::to_string(r.id) + ")";
      });
  m.def("parse_field_type", [](const std::string& s) { return FieldType::parse(s).name(); }, py::arg("name"));
}

}  // namespace topocoll::python
