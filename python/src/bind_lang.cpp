#include "binding.hpp"

namespace topocoll::python {

namespace {

py::object syntax_error_type;

/// [(name, [(field, field type), ...]), ...]
using RecordTypeList =
    py::typing::List<py::typing::Tuple<py::str, py::typing::List<py::typing::Tuple<py::str, py::str>>>>;

RecordTypeList record_types(const lang::Program& p) {
  RecordTypeList out;
  for (const RecordType& t : p.record_types()) {
    py::list fields;
    for (const auto& [name, type] : t.fields) fields.append(py::make_tuple(name, type.name()));
    out.append(py::make_tuple(t.name, fields));
  }
  return out;
}

}  // namespace

void bind_lang(py::module_& m) {
  syntax_error_type = py::reinterpret_steal<py::object>(PyErr_NewExceptionWithDoc(
      "topocoll._core.MGSSyntaxError",
      "An error in an MGS program: its file, line and column, the line and a caret (a ValueError).",
      PyExc_ValueError, nullptr));
  m.attr("MGSSyntaxError") = syntax_error_type;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const lang::SyntaxError& e) {
      py::object error = syntax_error_type(py::str(e.what()));
      error.attr("file") = e.file();
      error.attr("line") = e.line();
      error.attr("column") = e.column();
      error.attr("message") = e.message();
      PyErr_SetObject(syntax_error_type.ptr(), error.ptr());
    }
  });

  py::class_<lang::Program>(m, "MgsProgram", "An MGS program compiled to the rule and patch IR.")
      .def_property_readonly("name", [](const lang::Program& p) { return p.source().name(); })
      .def("describe", &lang::Program::describe)
      .def("transformations", &lang::Program::transformations)
      .def("patches", &lang::Program::patches)
      .def("record_types", &record_types)
      .def("globals",
           [](const lang::Program& p) {
             Dict out;
             for (const auto& [n, v] : p.globals())
               out[py::str(n)] = std::visit([](const auto& x) { return py::cast(x); }, v);
             return out;
           })
      .def("phrases", &lang::Program::phrases);
  m.def("mgs_compile", &lang::compile, py::arg("text"), py::arg("name") = "<string>");
  m.def("mgs_load", &lang::load, py::arg("path"));

  py::class_<lang::Runner>(m, "MgsRunner", "Runs an MGS program's phrases (lang::Runner).")
      .def(py::init([](const lang::Program& program, int threads, std::uint64_t seed, py::object print,
                       py::object progress, py::object load_mesh) {
             lang::RunOptions o;
             o.threads = threads;
             o.seed = seed;
             // The engine copies these callbacks while the GIL is released (into each
             // application's options), so they hold the Python callable through a
             // shared_ptr: copies never touch its reference count, and the last one
             // lets go of it with the GIL held.
             auto held = [](py::object f) {
               return std::shared_ptr<py::object>(new py::object(std::move(f)), [](py::object* o) {
                 py::gil_scoped_acquire gil;
                 delete o;
               });
             };
             if (!print.is_none())
               o.print = [fn = held(print)](std::string_view s) {
                 py::gil_scoped_acquire gil;
                 (*fn)(std::string(s));
               };
             if (!progress.is_none())
               o.progress = [fn = held(progress)](const std::string& what, std::int64_t done,
                                                  std::int64_t total) {
                 py::gil_scoped_acquire gil;
                 // Ctrl-C reaches the run here, between steps.
                 if (PyErr_CheckSignals() != 0) throw py::error_already_set();
                 (*fn)(what, done, total);
               };
             if (!load_mesh.is_none())
               o.load_mesh = [fn = held(load_mesh)](const std::string& path) {
                 py::gil_scoped_acquire gil;
                 return py::cast<const Complex&>((*fn)(path)).copy();
               };
             return std::make_unique<lang::Runner>(program, std::move(o));
           }),
           py::arg("program"), py::arg("threads") = 0, py::arg("seed") = 0, py::arg("print") = py::none(),
           py::arg("progress") = py::none(), py::arg("load_mesh") = py::none(), py::keep_alive<1, 2>())
      .def("run", &lang::Runner::run, py::call_guard<py::gil_scoped_release>())
      .def("collections", &lang::Runner::collections)
      .def("collection", &lang::Runner::collection, py::arg("name"),
           py::return_value_policy::reference_internal)
      .def("show", &lang::Runner::show, py::arg("name"));
}

}  // namespace topocoll::python
