// Patch transformations: the patch IR (clauses, incidences, near, operations),
// compilation, matching, the scheduler, and the model library's patches and
// subdivision schemes. Mechanical: the Python package (topocoll.patches) builds
// the IR from its clause and expression objects.
#include <Python.h>

#include "binding.hpp"
#include "topocoll/models/models.hpp"
#include "topocoll/rewrite/apply.hpp"
#include "topocoll/rewrite/compiled_patch.hpp"
#include "topocoll/rewrite/patch.hpp"

namespace topocoll::python {

namespace {

using namespace topocoll::rewrite;
using E = std::shared_ptr<ExprNode>;  // Expr is shared_ptr<const ExprNode>; Python holds shared_ptr<ExprNode>

E wrap(const Expr& e) {
  return std::const_pointer_cast<ExprNode>(e);
}

using Assignments = std::vector<std::pair<std::string, E>>;

std::vector<std::pair<std::string, Expr>> unwrap(const Assignments& a) {
  return {a.begin(), a.end()};
}

Assignments wrap_all(const std::vector<std::pair<std::string, Expr>>& a) {
  Assignments out;
  for (const auto& [n, e] : a) out.emplace_back(n, wrap(e));
  return out;
}

void bind_clauses(py::module_& m) {
  py::class_<Clause>(m, "Clause", "One clause of a patch: name:[dim=d, lists, tests].")
      .def(py::init<>())
      .def_readwrite("name", &Clause::name)
      .def_readwrite("dim", &Clause::dim)
      .def_readwrite("record_type", &Clause::record_type)
      .def_property(
          "test", [](const Clause& c) { return wrap(c.test); }, [](Clause& c, E t) { c.test = t; })
      .def_readwrite("faces", &Clause::faces)
      .def_readwrite("vertices", &Clause::vertices)
      .def_readwrite("cofaces", &Clause::cofaces)
      .def_readwrite("keep", &Clause::keep)
      .def_readwrite("on_boundary", &Clause::on_boundary);

  py::class_<Incidence>(m, "Incidence", "lower < upper: clause lower is incident to clause upper.")
      .def(py::init([](std::string lower, std::string upper) {
             return Incidence{std::move(lower), std::move(upper)};
           }),
           py::arg("lower"), py::arg("upper"))
      .def_readwrite("lower", &Incidence::lower)
      .def_readwrite("upper", &Incidence::upper);

  py::class_<Near>(m, "Near", "The centroids of clauses a and b are within radius.")
      .def(py::init(
               [](std::string a, std::string b, double r) { return Near{std::move(a), std::move(b), r}; }),
           py::arg("a"), py::arg("b"), py::arg("radius"))
      .def_readwrite("a", &Near::a)
      .def_readwrite("b", &Near::b)
      .def_readwrite("radius", &Near::radius);
}

void bind_operations(py::module_& m) {
  py::class_<PatchOp> op(m, "PatchOp", "One operation of a patch's right-hand side.");
  py::enum_<PatchOp::Kind>(op, "Kind")
      .value("merge", PatchOp::Kind::merge)
      .value("split_edge", PatchOp::Kind::split_edge)
      .value("split_face", PatchOp::Kind::split_face)
      .value("split_volume", PatchOp::Kind::split_volume)
      .value("remove", PatchOp::Kind::remove)
      .value("contract", PatchOp::Kind::contract)
      .value("set", PatchOp::Kind::set)
      .value("partition", PatchOp::Kind::partition);
  op.def_readonly("kind", &PatchOp::kind)
      .def_readonly("cells", &PatchOp::cells)
      .def_readonly("creates", &PatchOp::creates)
      .def_readonly("creates2", &PatchOp::creates2)
      .def_readonly("polygons", &PatchOp::polygons)
      .def_readonly("pieces", &PatchOp::pieces)
      .def_property(
          "values",
          [](const PatchOp& o) {
            std::vector<std::pair<std::string, Assignments>> out;
            for (const auto& [target, fields] : o.values) out.emplace_back(target, wrap_all(fields));
            return out;
          },
          [](PatchOp& o, const std::vector<std::pair<std::string, Assignments>>& v) {
            o.values.clear();
            for (const auto& [target, fields] : v) o.values.emplace_back(target, unwrap(fields));
          });

  m.def("patch_merge", &merge, py::arg("a"), py::arg("b"));
  m.def("patch_split_edge", &split_edge, py::arg("edge"), py::arg("vertex"), py::arg("new_edge") = "");
  m.def("patch_split_face", &split_face, py::arg("face"), py::arg("from_"), py::arg("to"), py::arg("edge"),
        py::arg("new_face") = "");
  m.def("patch_split_volume", &split_volume, py::arg("volume"), py::arg("loop"), py::arg("face"),
        py::arg("new_volume") = "");
  m.def("patch_remove", &remove_cell, py::arg("cell"));
  m.def("patch_contract", &contract, py::arg("edge"));
  m.def(
      "patch_set",
      [](std::string cell, const Assignments& values) { return set_values(std::move(cell), unwrap(values)); },
      py::arg("cell"), py::arg("values"));
  m.def("patch_partition", &partition, py::arg("face"), py::arg("polygons"),
        py::arg("pieces") = std::vector<std::string>{}, py::arg("inner") = "");
  m.def(
      "patch_with_values",
      [](PatchOp o, const Assignments& values) { return with_values(std::move(o), unwrap(values)); },
      py::arg("op"), py::arg("values"));
}

void bind_patches(py::module_& m) {
  py::class_<Patch>(m, "Patch", "A patch transformation (IR).")
      .def(py::init<>())
      .def_readwrite("name", &Patch::name)
      .def_readwrite("clauses", &Patch::clauses)
      .def_readwrite("incidences", &Patch::incidences)
      .def_readwrite("near", &Patch::near)
      .def_property(
          "predicate", [](const Patch& p) { return wrap(p.predicate); },
          [](Patch& p, E e) { p.predicate = e; })
      .def_property_readonly("has_predicate_function",
                             [](const Patch& p) { return static_cast<bool>(p.predicate_function); })
      .def(
          "set_predicate_function",
          [](Patch& p, py::object fn) { p.predicate_function = python_guard(std::move(fn)); },
          py::arg("function"))
      .def_readwrite("rhs", &Patch::rhs)
      .def_readwrite("rate", &Patch::rate)
      .def(
          "set_parameters", [](Patch& p, const Dict& d) { p.parameters = parameter_values(d); },
          py::arg("parameters"))
      .def("parameter_names", [](const Patch& p) {
        std::vector<std::string> out;
        for (const auto& [k, v] : p.parameters) out.push_back(k);
        return out;
      });

  py::class_<CompiledPatch>(m, "CompiledPatch")
      .def(py::init<const Patch&, Complex&>(), py::arg("patch"), py::arg("complex"))
      .def("source", &CompiledPatch::source, py::return_value_policy::copy)
      .def("explain", &CompiledPatch::explain, py::arg("complex"))
      .def(
          "match",
          [](const CompiledPatch& p, Complex& c, const Dict& params, int threads) {
            PatchMatches ms;
            {
              const auto values = parameter_values(params);
              py::gil_scoped_release release;
              ms = p.match(c, values, threads);
            }
            const auto K = static_cast<py::ssize_t>(p.source().clauses.size());
            py::array_t<std::int64_t> out({static_cast<py::ssize_t>(ms.size()), K});
            std::copy(ms.cells.begin(), ms.cells.end(), out.mutable_data());
            return out;
          },
          py::arg("complex"), py::arg("parameters"), py::arg("threads"));
}

void bind_apply_patch(py::module_& m) {
  m.def("apply_patch", &apply_from_python<CompiledPatch>, py::arg("complex"), py::arg("patch"),
        py::arg("strategy"), py::arg("iterations"), py::arg("until_fixpoint"), py::arg("seed"),
        py::arg("first_step"), py::arg("threads"), py::arg("parameters"), py::arg("progress"),
        py::arg("every"), py::arg("max_cells") = 0, py::arg("max_bytes") = 0);
  m.def("default_max_bytes", &default_max_bytes);
}

void bind_patch_models(py::module_& m) {
  py::class_<models::Subdivision>(m, "Subdivision",
                                  "A subdivision scheme: transformations and patches per level.")
      .def_readonly("name", &models::Subdivision::name)
      .def_readonly("before", &models::Subdivision::before)
      .def_readonly("edges", &models::Subdivision::edges)
      .def_readonly("faces", &models::Subdivision::faces)
      .def_readonly("after", &models::Subdivision::after)
      .def_property_readonly("records", [](const models::Subdivision& s) {
        std::vector<std::pair<std::string, std::vector<std::pair<std::string, std::string>>>> out;
        for (const RecordType& r : s.records) {
          std::vector<std::pair<std::string, std::string>> fields;
          for (const auto& [f, t] : r.fields) fields.emplace_back(f, t.name());
          out.emplace_back(r.name, std::move(fields));
        }
        return out;
      });

  m.def(
      "model_surgery",
      [](int dimension, double epsilon, int corners, const std::string& field, const std::string& first,
         const std::string& second) {
        return models::surgery(dimension, epsilon, corners, {field, first, second});
      },
      py::arg("dimension"), py::arg("epsilon"), py::arg("corners"), py::arg("field") = "",
      py::arg("first") = "", py::arg("second") = "");
  m.def("model_division", &models::division, py::arg("flag"));
  m.def("model_quad_division", &models::quad_division, py::arg("min_area"), py::arg("axis"),
        py::arg("rest_length"), py::arg("vertex_means"));
  m.def("model_death", &models::death, py::arg("dimension"), py::arg("flag"));
  m.def("model_collapse", &models::collapse, py::arg("flag"));
  m.def("model_loop_subdivision", &models::loop_subdivision);
  m.def("model_catmull_clark", &models::catmull_clark);
  m.def("model_sierpinski", &models::sierpinski, py::arg("embedding"));
  m.def("model_refine", &models::refine, py::arg("complex"), py::arg("scheme"), py::arg("levels"),
        py::arg("threads"), py::call_guard<py::gil_scoped_release>());
}

}  // namespace

void bind_patch(py::module_& m) {
  bind_clauses(m);
  bind_operations(m);
  bind_patches(m);
  bind_apply_patch(m);
  bind_patch_models(m);
}

}  // namespace topocoll::python
