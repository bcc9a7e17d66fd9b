#include <Python.h>

#include "binding.hpp"
#include "topocoll/scene/fold_scene.hpp"

namespace topocoll::python {

namespace {

/// Runs with the GIL released; every `every` steps it takes the GIL back, calls the
/// Python progress callback with the steps done since the last call, and checks for
/// Ctrl-C (KeyboardInterrupt), which stops the run like any exception the callback raises.
Mechanics::Run python_run(std::int64_t steps_before, std::int64_t max_steps, double until_time,
                          py::object stop, py::object progress, std::int64_t every) {
  Mechanics::Run run;
  run.max_steps = max_steps;
  run.until_time = until_time;
  run.every = every;
  auto reported = std::make_shared<std::int64_t>(steps_before);
  if (!stop.is_none())
    run.stop = [stop](const Mechanics&) {
      py::gil_scoped_acquire gil;
      return stop().cast<bool>();
    };
  run.progress = [progress, reported](const Mechanics& m) {
    py::gil_scoped_acquire gil;
    const std::int64_t done = m.steps() - *reported;
    *reported = m.steps();
    if (!progress.is_none() && done > 0) progress(done);
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
  };
  return run;
}

std::int64_t run_mechanics(Mechanics& m, std::int64_t max_steps, double until_time, py::object stop,
                           py::object progress, std::int64_t every) {
  const Mechanics::Run run =
      python_run(m.steps(), max_steps, until_time, std::move(stop), std::move(progress), every);
  py::gil_scoped_release release;
  return m.run(run);
}

Dict diagnostics(const Diagnostics& d) {
  py::dict out;
  out["step"] = d.step;
  out["time"] = d.time;
  out["kinetic"] = d.kinetic;
  out["potential"] = d.potential;
  out["energy"] = d.energy();
  out["momentum"] = py::make_tuple(d.momentum[0], d.momentum[1], d.momentum[2]);
  out["angular_momentum"] =
      py::make_tuple(d.angular_momentum[0], d.angular_momentum[1], d.angular_momentum[2]);
  return out;
}

/// Every spring once, expanded per spring (copies; for checks and baselines).
Dict spring_arrays(const Mechanics& x) {
  const SpringNetwork& net = x.network();
  const SpringModel& model = x.options().springs;
  std::vector<std::int64_t> a, b;
  std::vector<double> start, end, k, mu;
  for (std::size_t c = 0; c < 2; ++c) {
    const SpringClass& params = c == 0 ? model.sides : model.diagonals;
    net.classes[c].for_each_spring([&](Index owner, Index other, double s0, double s1, Index) {
      a.push_back(owner);
      b.push_back(other);
      start.push_back(s0);
      end.push_back(s1);
      k.push_back(params.k);
      mu.push_back(params.mu);
    });
  }
  py::dict out;
  out["a"] = py::array_t<std::int64_t>(static_cast<py::ssize_t>(a.size()), a.data());
  out["b"] = py::array_t<std::int64_t>(static_cast<py::ssize_t>(b.size()), b.data());
  out["rest_start"] = py::array_t<double>(static_cast<py::ssize_t>(start.size()), start.data());
  out["rest_end"] = py::array_t<double>(static_cast<py::ssize_t>(end.size()), end.data());
  out["k"] = py::array_t<double>(static_cast<py::ssize_t>(k.size()), k.data());
  out["mu"] = py::array_t<double>(static_cast<py::ssize_t>(mu.size()), mu.data());
  return out;
}

void bind_integrators(py::module_& m) {
  py::enum_<Integrator>(m, "Integrator")
      .value("paper_euler", Integrator::paper_euler)
      .value("euler", Integrator::euler)
      .value("symplectic_euler", Integrator::symplectic_euler)
      .value("verlet", Integrator::verlet)
      .value("rk4", Integrator::rk4)
      .value("implicit_euler", Integrator::implicit_euler)
      .value("dopri5", Integrator::dopri5);
  m.def("parse_integrator", [](const std::string& s) { return parse_integrator(s); }, py::arg("name"));
  m.def(
      "integrators",
      [] {
        std::vector<std::string> out;
        for (Integrator i : all_integrators()) out.emplace_back(name(i));
        return out;
      },
      "Every integrator's name, in the engine's order.");
  m.def("integrator_order", [](Integrator i) { return order(i); }, py::arg("integrator"));
}

void bind_springs(py::module_& m) {
  py::class_<SpringClass>(m, "SpringClass")
      .def(py::init<>())
      .def_readwrite("k", &SpringClass::k)
      .def_readwrite("mu", &SpringClass::mu);
  py::class_<SpringModel>(m, "SpringModel")
      .def(py::init<>())
      .def_readwrite("sides", &SpringModel::sides)
      .def_readwrite("diagonals", &SpringModel::diagonals)
      .def_readwrite("with_diagonals", &SpringModel::with_diagonals)
      .def_readwrite("rest_start_field", &SpringModel::rest_start_field)
      .def_readwrite("rest_start", &SpringModel::rest_start)
      .def_readwrite("rest_end_field", &SpringModel::rest_end_field)
      .def_readwrite("rest_end", &SpringModel::rest_end)
      .def_readwrite("ramp_time", &SpringModel::ramp_time)
      .def_readwrite("mass", &SpringModel::mass)
      .def_readwrite("mass_field", &SpringModel::mass_field)
      .def_readwrite("drag", &SpringModel::drag);
}

void bind_integrator_options(py::module_& m) {
  py::class_<ExplicitOptions>(m, "ExplicitOptions")
      .def(py::init<>())
      .def_readwrite("dt", &ExplicitOptions::dt);
  py::class_<ImplicitEulerOptions>(m, "ImplicitEulerOptions")
      .def(py::init<>())
      .def_readwrite("dt", &ImplicitEulerOptions::dt)
      .def_readwrite("cg_tolerance", &ImplicitEulerOptions::cg_tolerance)
      .def_readwrite("cg_max_iterations", &ImplicitEulerOptions::cg_max_iterations)
      .def_readwrite("clamp_compression", &ImplicitEulerOptions::clamp_compression);
  py::class_<AdaptiveOptions>(m, "AdaptiveOptions")
      .def(py::init<>())
      .def_readwrite("dt", &AdaptiveOptions::dt)
      .def_readwrite("dt_min", &AdaptiveOptions::dt_min)
      .def_readwrite("dt_max", &AdaptiveOptions::dt_max)
      .def_readwrite("rtol", &AdaptiveOptions::rtol)
      .def_readwrite("atol", &AdaptiveOptions::atol)
      .def_readwrite("safety", &AdaptiveOptions::safety)
      .def_readwrite("fixed_step", &AdaptiveOptions::fixed_step);
  py::class_<IntegratorOptions>(m, "IntegratorOptions")
      .def(py::init<>())
      .def_readwrite("integrator", &IntegratorOptions::integrator)
      .def_readwrite("explicit_options", &IntegratorOptions::explicit_options)
      .def_readwrite("implicit_euler", &IntegratorOptions::implicit_euler)
      .def_readwrite("adaptive", &IntegratorOptions::adaptive)
      .def("set_dt", &IntegratorOptions::set_dt, py::arg("dt"))
      .def("dt", &IntegratorOptions::dt)
      .def("validate", &IntegratorOptions::validate);
  py::class_<MechanicsOptions>(m, "MechanicsOptions")
      .def(py::init<>())
      .def_readwrite("springs", &MechanicsOptions::springs)
      .def_readwrite("integrator", &MechanicsOptions::integrator)
      .def_readwrite("threads", &MechanicsOptions::threads)
      .def_property(
          "precision", [](const MechanicsOptions& o) { return std::string(name(o.precision)); },
          [](MechanicsOptions& o, const std::string& p) { o.precision = parse_precision(p); });
}

void bind_mechanics(py::module_& m) {
  py::class_<Mechanics>(m, "Mechanics")
      .def(py::init<Complex&, MechanicsOptions>(), py::arg("complex"), py::arg("options"),
           py::keep_alive<1, 2>())
      .def("step", &Mechanics::step, py::call_guard<py::gil_scoped_release>())
      .def("run", &run_mechanics, py::arg("max_steps"), py::arg("until_time"), py::arg("stop"),
           py::arg("progress"), py::arg("every"))
      .def_property_readonly("steps", &Mechanics::steps)
      .def_property_readonly("time", &Mechanics::time)
      .def_property_readonly("last_dt", &Mechanics::last_dt)
      .def_property_readonly("rejected_steps", &Mechanics::rejected_steps)
      .def_property_readonly("solver_iterations", &Mechanics::solver_iterations)
      .def_property_readonly("springs", [](const Mechanics& x) { return x.network().springs(); })
      .def("diagnostics", [](const Mechanics& x) { return diagnostics(x.diagnostics()); })
      .def("stiffest_mode",
           [](const Mechanics& x) {
             const StiffestMode s = x.stiffest_mode();
             return py::make_tuple(s.omega, s.zeta);
           })
      .def("stable_dt",
           [](const Mechanics& x) { return stable_dt(x.options().integrator.integrator, x.stiffest_mode()); })
      .def("ramp", &Mechanics::ramp, py::arg("t"))
      .def("spring_arrays", &spring_arrays);
}

void bind_fold_scene(py::module_& m) {
  py::class_<FoldOptions>(m, "FoldOptions")
      .def(py::init<>())
      .def_readwrite("dimension", &FoldOptions::dimension)
      .def_readwrite("nx", &FoldOptions::nx)
      .def_readwrite("ny", &FoldOptions::ny)
      .def_readwrite("a", &FoldOptions::a)
      .def_readwrite("k", &FoldOptions::k)
      .def_readwrite("mu", &FoldOptions::mu)
      .def_readwrite("m", &FoldOptions::m)
      .def_readwrite("ramp_time", &FoldOptions::ramp_time)
      .def_readwrite("epsilon", &FoldOptions::epsilon)
      .def_readwrite("drag", &FoldOptions::drag)
      .def_readwrite("integrator", &FoldOptions::integrator)
      .def_readwrite("threads", &FoldOptions::threads)
      .def_property(
          "precision", [](const FoldOptions& o) { return std::string(name(o.precision)); },
          [](FoldOptions& o, const std::string& p) { o.precision = parse_precision(p); });
  py::class_<FoldScene>(m, "FoldScene")
      .def(py::init<const FoldOptions&>(), py::arg("options"), py::call_guard<py::gil_scoped_release>())
      .def_property_readonly("complex", py::overload_cast<>(&FoldScene::complex),
                             py::return_value_policy::reference_internal)
      .def_property_readonly("mechanics", &FoldScene::mechanics, py::return_value_policy::reference_internal)
      .def("gap", &FoldScene::gap)
      .def("closed", &FoldScene::closed)
      .def("end_pairs", &FoldScene::end_pairs)
      .def("target", &FoldScene::target, py::arg("i"), py::arg("j"), py::arg("k"))
      .def(
          "run_until_closed",
          [](FoldScene& f, std::int64_t max_steps, py::object progress, std::int64_t every) {
            Mechanics::Run run =
                python_run(f.mechanics().steps(), max_steps, std::numeric_limits<double>::infinity(),
                           py::none(), std::move(progress), every);
            run.stop = [&f](const Mechanics&) { return f.closed(); };
            py::gil_scoped_release release;
            f.mechanics().run(run);
            return f.closed() ? f.mechanics().steps() : std::int64_t{-1};
          },
          py::arg("max_steps"), py::arg("progress"), py::arg("every"));
}

}  // namespace

void bind_dynamics(py::module_& m) {
  bind_integrators(m);
  bind_springs(m);
  bind_integrator_options(m);
  bind_mechanics(m);
  bind_fold_scene(m);
}

}  // namespace topocoll::python
