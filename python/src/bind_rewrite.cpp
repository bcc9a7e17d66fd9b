// Transformations: the rule IR, compilation, the scheduler and its loop. Mechanical: the
// Python package (topocoll.rules) builds the IR from its expression objects.
#include <Python.h>

#include <algorithm>

#include "binding.hpp"
#include "topocoll/models/models.hpp"
#include "topocoll/rewrite/apply.hpp"
#include "topocoll/rewrite/compiled_patch.hpp"
#include "topocoll/rewrite/compiled_transformation.hpp"

namespace topocoll::python {

namespace {

using namespace topocoll::rewrite;
using E = std::shared_ptr<ExprNode>;  // Expr is shared_ptr<const ExprNode>; Python holds shared_ptr<ExprNode>

/// A Python callable as a right-hand side: called with the complex and the matched
/// cells (int64 array, path order), it returns one mapping per cell.
RhsFunction python_rhs(py::object fn) {
  auto held = std::make_shared<py::object>(std::move(fn));
  return [held](const Complex& self, std::span<const CellId> cells) {
    py::gil_scoped_acquire gil;
    const CallbackPermit permit(self);
    py::array_t<CellId> ids(static_cast<py::ssize_t>(cells.size()));
    std::copy(cells.begin(), cells.end(), ids.mutable_data());
    py::object out = (*held)(py::cast(&self, py::return_value_policy::reference), ids);
    std::vector<Record> records;
    Values& values = const_cast<Values&>(self.values());  // interning the symbols it names
    for (py::handle item : out) {
      Record r;
      if (!py::isinstance<py::dict>(item))
        throw TypeError("a right-hand side function returns one dict per cell, not a " +
                        py::str(py::type::of(item).attr("__name__")).cast<std::string>());
      for (auto [key, value] : item.cast<py::dict>()) {
        if (!py::isinstance<py::str>(key))
          throw TypeError("a right-hand side function's field names are strings, not " +
                          py::repr(key).cast<std::string>());
        const auto name = key.cast<std::string>();
        r.set(name, to_value(values, value, name));
      }
      records.push_back(std::move(r));
    }
    return records;
  };
}

}  // namespace

GuardFunction python_guard(py::object fn) {
  auto held = std::make_shared<py::object>(std::move(fn));
  return [held](const Complex& self, std::span<const CellId> cells) {
    py::gil_scoped_acquire gil;
    const CallbackPermit permit(self);
    py::array_t<CellId> ids(static_cast<py::ssize_t>(cells.size()));
    std::copy(cells.begin(), cells.end(), ids.mutable_data());
    return (*held)(py::cast(&self, py::return_value_policy::reference), ids).cast<bool>();
  };
}

Value constant_value(py::handle o) {
  if (py::isinstance<py::bool_>(o) || is_numpy_scalar(o, "bool_")) return o.cast<bool>();
  if (py::isinstance<CellRef>(o)) return o.cast<CellRef>();
  if (py::isinstance<py::int_>(o) || is_numpy_scalar(o, "integer"))
    return int64_value(o, "a constant in a rule");
  if (py::isinstance<py::float_>(o) || is_numpy_scalar(o, "floating")) return o.cast<double>();
  throw TypeError("a constant in a rule must be a float, int, bool or topocoll.CellRef, not a " +
                  py::str(py::type::of(o).attr("__name__")).cast<std::string>());
}

std::map<std::string, Value> parameter_values(const Dict& d) {
  std::map<std::string, Value> out;
  for (auto [k, v] : d) {
    // A key that is not a str would fail in pybind11's caster, as a RuntimeError.
    if (!py::isinstance<py::str>(k))
      throw TypeError("parameter names are strings, not " + py::repr(k).cast<std::string>());
    out[k.cast<std::string>()] = constant_value(v);
  }
  return out;
}

/// Options of a Python apply: the progress callback runs with the GIL every `every`
/// steps, receives the steps done since its last call (tqdm's update) and is where
/// Ctrl-C is noticed.
ApplyOptions python_options(const std::string& strategy, std::int64_t iterations, bool until_fixpoint,
                            std::uint64_t seed, std::int64_t first_step, int threads, const Dict& parameters,
                            py::object progress, std::int64_t every) {
  ApplyOptions o;
  o.strategy = parse_strategy(strategy);
  o.iterations = iterations;
  o.until_fixpoint = until_fixpoint;
  o.seed = seed;
  o.first_step = first_step;
  o.threads = threads;
  o.parameters = parameter_values(parameters);
  o.every = every;
  auto reported = std::make_shared<std::int64_t>(0);
  auto held = std::make_shared<py::object>(std::move(progress));
  o.progress = [held, reported](std::int64_t done) {
    py::gil_scoped_acquire gil;
    const std::int64_t delta = done - *reported;
    *reported = done;
    if (!held->is_none() && delta > 0) (*held)(delta);
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
  };
  return o;
}

Dict result_dict(const ApplyResult& r) {
  py::dict d;
  d["steps"] = r.steps;
  d["fixpoint"] = r.fixpoint;
  d["applied"] = r.applied;
  d["time"] = r.time;
  const bool renumbered = r.renamed.has_value();
  d["renamed"] = renumbered ? renumbering_arrays(*r.renamed) : py::tuple();
  return d;
}

namespace {

void bind_operators(py::module_& m) {
  py::enum_<Op>(m, "Op")
      .value("add", Op::add)
      .value("sub", Op::sub)
      .value("mul", Op::mul)
      .value("div", Op::div)
      .value("min", Op::min)
      .value("max", Op::max)
      .value("eq", Op::eq)
      .value("ne", Op::ne)
      .value("lt", Op::lt)
      .value("le", Op::le)
      .value("gt", Op::gt)
      .value("ge", Op::ge)
      .value("logical_and", Op::logical_and)
      .value("logical_or", Op::logical_or)
      .value("neg", Op::neg)
      .value("logical_not", Op::logical_not)
      .value("sqrt", Op::sqrt)
      .value("abs", Op::abs)
      .value("to_float", Op::to_float)
      .value("cos", Op::cos)
      .value("sin", Op::sin)
      .value("exp", Op::exp)
      .value("log", Op::log);
  py::enum_<FoldOver>(m, "FoldOver")
      .value("neighbors", FoldOver::neighbors)
      .value("faces", FoldOver::faces)
      .value("cofaces", FoldOver::cofaces)
      .value("incident", FoldOver::incident);
}

void bind_expressions(py::module_& m) {
  py::class_<ExprNode, std::shared_ptr<ExprNode>>(m, "Expr", "A rule expression (IR node).")
      .def("__str__", [](const std::shared_ptr<ExprNode>& e) { return to_string(e); });
  auto wrap = [](Expr e) { return std::const_pointer_cast<ExprNode>(e); };
  m.def(
      "expr_constant", [wrap](py::handle v) { return wrap(constant(constant_value(v))); }, py::arg("value"));
  m.def("expr_symbol", [wrap](std::string n) { return wrap(symbol(std::move(n))); }, py::arg("name"));
  m.def("expr_parameter", [wrap](std::string n) { return wrap(parameter(std::move(n))); }, py::arg("name"));
  m.def(
      "expr_field", [wrap](int k, std::string n) { return wrap(field(k, std::move(n))); }, py::arg("element"),
      py::arg("name"));
  m.def("expr_cell", [wrap](int k) { return wrap(cell(k)); }, py::arg("element"));
  m.def(
      "expr_cell_field", [wrap](E ref, std::string n) { return wrap(cell_field(ref, std::move(n))); },
      py::arg("ref"), py::arg("name"));
  m.def("expr_unary", [wrap](Op op, E a) { return wrap(unary(op, a)); }, py::arg("op"), py::arg("a"));
  m.def(
      "expr_binary", [wrap](Op op, E a, E b) { return wrap(binary(op, a, b)); }, py::arg("op"), py::arg("a"),
      py::arg("b"));
  m.def(
      "expr_select", [wrap](E c, E a, E b) { return wrap(select(c, a, b)); }, py::arg("condition"),
      py::arg("a"), py::arg("b"));
  m.def(
      "expr_fold",
      [wrap](FoldOver over, int element, std::vector<std::string> names, std::vector<E> init,
             std::vector<E> step) {
        return wrap(
            fold(over, element, std::move(names), {init.begin(), init.end()}, {step.begin(), step.end()}));
      },
      py::arg("over"), py::arg("element"), py::arg("names"), py::arg("initial"), py::arg("step"));
  m.def(
      "expr_incident_fold",
      [wrap](int element, int dim, std::vector<std::string> names, std::vector<E> init, std::vector<E> step) {
        return wrap(incident_fold(element, dim, std::move(names), {init.begin(), init.end()},
                                  {step.begin(), step.end()}));
      },
      py::arg("element"), py::arg("dim"), py::arg("names"), py::arg("initial"), py::arg("step"));
  m.def(
      "expr_fold_result", [wrap](E f, std::string n) { return wrap(fold_result(f, std::move(n))); },
      py::arg("fold"), py::arg("name"));
  m.def(
      "expr_accumulator", [wrap](std::string n) { return wrap(accumulator(std::move(n))); }, py::arg("name"));
  m.def("expr_item_field", [wrap](std::string n) { return wrap(item_field(std::move(n))); }, py::arg("name"));
  m.def("expr_item_cell", [wrap]() { return wrap(item_cell()); });
}

void bind_rules(py::module_& m) {
  py::class_<Element>(m, "Element")
      .def(py::init<>())
      .def_readwrite("name", &Element::name)
      .def_readwrite("symbol", &Element::symbol)
      .def_readwrite("record_type", &Element::record_type)
      .def_property(
          "test", [](const Element& e) { return std::const_pointer_cast<ExprNode>(e.test); },
          [](Element& e, E t) { e.test = t; })
      .def_readwrite("min_repeat", &Element::min_repeat)
      .def_readwrite("max_repeat", &Element::max_repeat);

  py::class_<Replacement>(m, "Replacement")
      .def_static("keep", &Replacement::keep_value)
      .def_static(
          "value", [](E e) { return Replacement::value(e); }, py::arg("value"))
      .def_static(
          "fuse",
          [](std::vector<std::pair<std::string, E>> a) {
            return Replacement::fuse_with({a.begin(), a.end()});
          },
          py::arg("assignments"))
      .def_static(
          "record",
          [](std::vector<std::pair<std::string, E>> a) {
            return Replacement::new_record({a.begin(), a.end()});
          },
          py::arg("assignments"))
      .def_static("copy", &Replacement::copy_of, py::arg("element"));

  py::class_<Rule>(m, "Rule")
      .def(py::init<>())
      .def_readwrite("name", &Rule::name)
      .def_readwrite("pattern", &Rule::pattern)
      .def_property(
          "guard", [](const Rule& r) { return std::const_pointer_cast<ExprNode>(r.guard); },
          [](Rule& r, E g) { r.guard = g; })
      .def_readwrite("replacement", &Rule::replacement)
      .def_readwrite("rate", &Rule::rate)
      .def(
          "set_function", [](Rule& r, py::object fn) { r.function = python_rhs(std::move(fn)); },
          py::arg("function"))
      .def(
          "set_guard_function",
          [](Rule& r, py::object fn) { r.guard_function = python_guard(std::move(fn)); },
          py::arg("function"));
}

void bind_transformations(py::module_& m) {
  py::class_<Transformation>(m, "Transformation")
      .def(py::init<>())
      .def_readwrite("name", &Transformation::name)
      .def_readwrite("n", &Transformation::n)
      .def_readwrite("p", &Transformation::p)
      .def_readwrite("value_field", &Transformation::value_field)
      .def_readwrite("rules", &Transformation::rules)
      .def(
          "set_parameters", [](Transformation& t, const Dict& d) { t.parameters = parameter_values(d); },
          py::arg("parameters"));

  py::class_<CompiledTransformation>(m, "CompiledTransformation")
      .def(py::init<const Transformation&, Complex&>(), py::arg("transformation"), py::arg("complex"))
      .def("explain", &CompiledTransformation::explain)
      .def("rules", &CompiledTransformation::rules)
      .def("created_fields",
           [](const CompiledTransformation& t) {
             std::vector<std::pair<std::string, std::string>> out;
             for (const auto& [name, type] : t.created_fields()) out.emplace_back(name, type.name());
             return out;
           })
      .def(
          "match",
          [](const CompiledTransformation& t, Complex& c, std::size_t rule, const Dict& params, int threads) {
            MatchSet ms;
            {
              const auto p = parameter_values(params);
              py::gil_scoped_release release;
              ms = t.match(c, rule, {}, p, threads);
            }
            py::typing::List<py::array_t<CellId>> out;
            for (std::size_t k = 0; k < ms.size(); ++k) {
              auto cells = ms.match(k);
              py::array_t<CellId> a(static_cast<py::ssize_t>(cells.size()));
              std::copy(cells.begin(), cells.end(), a.mutable_data());
              out.append(a);
            }
            return out;
          },
          py::arg("complex"), py::arg("rule"), py::arg("parameters"), py::arg("threads"));
}

/// The strategies of the scheduler, by the engine's names.
std::vector<std::string> strategy_names() {
  std::vector<std::string> out;
  for (Strategy s : all_strategies()) out.emplace_back(name(s));
  return out;
}

void bind_apply(py::module_& m) {
  m.def("strategies", &strategy_names, "The scheduler's strategies, by name.");
  m.def("apply", &apply_from_python<CompiledTransformation>, py::arg("complex"), py::arg("transformation"),
        py::arg("strategy"), py::arg("iterations"), py::arg("until_fixpoint"), py::arg("seed"),
        py::arg("first_step"), py::arg("threads"), py::arg("parameters"), py::arg("progress"),
        py::arg("every"), py::arg("max_cells") = 0, py::arg("max_bytes") = 0);
}

void bind_transformation_models(py::module_& m) {
  m.def("model_token", &models::token, py::arg("n"), py::arg("p"));
  m.def("model_init_vertices", &models::init_vertices, py::arg("embedding"));
  m.def("model_init_edges", &models::init_edges, py::arg("embedding"));
  m.def("model_update_spring", &models::update_spring, py::arg("embedding"));
  m.def("model_integration", &models::integration, py::arg("embedding"));
  m.def("model_game_of_life", &models::game_of_life, py::arg("field"));
  m.def("model_diffusion", &models::diffusion, py::arg("n"), py::arg("p"), py::arg("field"));
  m.def(
      "declare_mechanics_records",
      [](Complex& c, int embedding) { models::declare_mechanics_records(c.values(), embedding); },
      py::arg("complex"), py::arg("embedding"));
}

/// A Python callable as a loop action: called with the GIL, with the complex and the step.
std::function<void(Complex&, std::int64_t)> python_action(py::object fn) {
  auto held = std::make_shared<py::object>(std::move(fn));
  return [held](Complex& c, std::int64_t step) {
    py::gil_scoped_acquire gil;
    (*held)(py::cast(&c, py::return_value_policy::reference), step);
  };
}

/// The options of one loop entry (the loop sets the iterations and the step).
ApplyOptions loop_options(const std::string& strategy, std::uint64_t seed, int threads,
                          const Dict& parameters) {
  return python_options(strategy, 1, false, seed, 0, threads, parameters, py::none(), 100);
}

}  // namespace

void bind_rewrite(py::module_& m) {
  bind_operators(m);
  bind_expressions(m);
  bind_rules(m);
  bind_transformations(m);
  bind_apply(m);
  bind_transformation_models(m);
}

void bind_loop(py::module_& m) {
  py::class_<Loop>(m, "Loop", "Transformations, patches and actions run in one loop (topocoll::Loop).")
      .def(py::init<Complex&>(), py::arg("complex"), py::keep_alive<1, 2>())
      .def(
          "add",
          [](Loop& loop, const CompiledTransformation& t, const std::string& strategy, std::uint64_t seed,
             int threads, const Dict& parameters,
             std::int64_t period) { loop.add(t, loop_options(strategy, seed, threads, parameters), period); },
          py::arg("transformation"), py::arg("strategy") = "maximal_parallel", py::arg("seed") = 0,
          py::arg("threads") = 0, py::arg("parameters") = Dict(), py::arg("period") = 1,
          py::keep_alive<1, 2>())
      .def(
          "add",
          [](Loop& loop, const CompiledPatch& p, const std::string& strategy, std::uint64_t seed, int threads,
             const Dict& parameters,
             std::int64_t period) { loop.add(p, loop_options(strategy, seed, threads, parameters), period); },
          py::arg("patch"), py::arg("strategy") = "maximal_parallel", py::arg("seed") = 0,
          py::arg("threads") = 0, py::arg("parameters") = Dict(), py::arg("period") = 1,
          py::keep_alive<1, 2>())
      .def(
          "add_action",
          [](Loop& loop, py::object action, std::int64_t period) {
            loop.add(python_action(std::move(action)), period);
          },
          py::arg("action"), py::arg("period") = 1)
      .def("run", &Loop::run, py::arg("steps"), py::call_guard<py::gil_scoped_release>())
      .def_property_readonly("step", &Loop::step)
      .def_property_readonly("time", &Loop::time);
}

}  // namespace topocoll::python
