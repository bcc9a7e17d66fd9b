// Binding of the scene module: the flagship tube scene and the growing tissue.
#include "binding.hpp"

namespace topocoll::python {

namespace {

Dict energy_dict(const SeamEnergy& e) {
  py::dict out;
  out["energy"] = e.total.energy();
  out["kinetic"] = e.total.kinetic;
  out["potential"] = e.total.potential;
  out["seam_potential"] = e.seam_potential;
  out["seam_kinetic"] = e.seam_kinetic;
  return out;
}

py::tuple as_tuple(const std::vector<CellId>& v) {
  py::tuple t(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) t[i] = v[i];
  return t;
}

Dict summary_dict(const TubeSummary& s, int D) {
  py::dict out;
  auto counts = [D](const Counts& n) {
    py::tuple t(static_cast<std::size_t>(D + 1));
    for (int d = 0; d <= D; ++d) t[static_cast<std::size_t>(d)] = n[d];
    return t;
  };
  py::list merges;
  for (const MergeEvent& e : s.merges) {
    py::dict m;
    m["step"] = e.step;
    m["time"] = e.time;
    m["pairs"] = e.pairs;
    m["gap"] = e.gap;
    m["before"] = energy_dict(e.before);
    m["after"] = energy_dict(e.after);
    m["elsewhere"] = e.elsewhere;
    merges.append(m);
  }
  out["closure_step"] = s.closure_step;
  out["closure_time"] = s.closure_time;
  out["merged_pairs"] = s.merged_pairs;
  out["merges"] = merges;
  out["counts_before"] = counts(s.before);
  out["counts_after"] = counts(s.after);
  out["betti_before"] = as_tuple(s.betti_before);
  out["betti_after"] = as_tuple(s.betti_after);
  out["valid_after"] = s.valid_after;
  out["tube"] = s.tube;
  out["problem"] = s.problem;
  out["max_energy_rise_after"] = s.max_energy_rise_after;
  out["energy_settled"] = s.energy_settled;
  out["token_start"] = s.token_start;
  out["token_steps"] = s.token_steps;
  out["token_laps"] = s.token_laps;
  out["seam_crossings"] = s.seam_crossings;
  out["token_turns"] = s.token_turns;
  out["surgery_checks"] = s.surgery_checks;
  out["reach_checks"] = s.reach_checks;
  out["seconds"] = py::make_tuple(s.seconds_fold, s.seconds_after);
  return out;
}

Dict stats_dict(const GrowthStats& s) {
  py::dict out;
  out["divisions"] = s.divisions;
  out["division_batches"] = s.division_batches;
  out["division_tries"] = s.division_tries;
  out["mass_before_division"] = s.mass_before_division;
  out["seconds_mechanics"] = s.seconds_mechanics;
  out["seconds_growth"] = s.seconds_growth;
  out["seconds_division"] = s.seconds_division;
  return out;
}

void bind_growth(py::module_& m) {
  py::class_<GrowthOptions>(m, "GrowthOptions")
      .def(py::init<>())
      .def_readwrite("initial_cells", &GrowthOptions::initial_cells)
      .def_readwrite("a", &GrowthOptions::a)
      .def_readwrite("k", &GrowthOptions::k)
      .def_readwrite("mu", &GrowthOptions::mu)
      .def_readwrite("cell_mass", &GrowthOptions::cell_mass)
      .def_readwrite("growth_rate", &GrowthOptions::growth_rate)
      .def_readwrite("rate_spread", &GrowthOptions::rate_spread)
      .def_readwrite("division_area", &GrowthOptions::division_area)
      .def_readwrite("grow_every", &GrowthOptions::grow_every)
      .def_readwrite("divide_every", &GrowthOptions::divide_every)
      .def_readwrite("drag", &GrowthOptions::drag)
      .def_readwrite("integrator", &GrowthOptions::integrator)
      .def_readwrite("seed", &GrowthOptions::seed)
      .def_readwrite("threads", &GrowthOptions::threads);
  py::class_<GrowthScene>(m, "GrowthScene")
      .def(py::init<const GrowthOptions&>(), py::arg("options"))
      .def_property_readonly("complex", py::overload_cast<>(&GrowthScene::complex),
                             py::return_value_policy::reference_internal)
      .def_property_readonly("mechanics", py::overload_cast<>(&GrowthScene::mechanics),
                             py::return_value_policy::reference_internal)
      .def_property_readonly("cells", &GrowthScene::cells)
      .def_property_readonly("mass", &GrowthScene::mass)
      .def_property_readonly("stats", [](const GrowthScene& s) { return stats_dict(s.stats()); })
      .def("step",
           [](GrowthScene& s) {
             py::gil_scoped_release release;
             return s.step();
           })
      .def(
          "run",
          [](GrowthScene& scene, CellId until_cells, std::int64_t max_steps, py::object progress,
             std::int64_t every, std::string series, std::int64_t frame_every) {
            GrowthScene::Run run;
            run.until_cells = until_cells;
            run.max_steps = max_steps;
            run.every = every;
            run.series = series;
            run.frame_every = frame_every;
            // Progress calls are where Ctrl-C is noticed; without a callback, a check alone.
            run.progress = [progress](const GrowthScene& s) {
              py::gil_scoped_acquire gil;
              if (!progress.is_none()) progress(s.cells(), s.mechanics().steps());
              if (PyErr_CheckSignals() != 0) throw py::error_already_set();
            };
            py::gil_scoped_release release;
            return scene.run(run);
          },
          py::arg("until_cells"), py::arg("max_steps"), py::arg("progress"), py::arg("every"),
          py::arg("series"), py::arg("frame_every"));
}

}  // namespace

void bind_scene(py::module_& m) {
  bind_growth(m);
  py::class_<TubeOptions>(m, "TubeOptions")
      .def(py::init<>())
      .def_readwrite("fold", &TubeOptions::fold)
      .def_readwrite("max_fold_steps", &TubeOptions::max_fold_steps)
      .def_readwrite("check_every", &TubeOptions::check_every)
      .def_readwrite("settle_steps", &TubeOptions::settle_steps)
      .def_readwrite("laps", &TubeOptions::laps)
      .def_readwrite("mechanics_per_token_step", &TubeOptions::mechanics_per_token_step);
  py::class_<TubeScene>(m, "TubeScene")
      .def(py::init<const TubeOptions&>(), py::arg("options"))
      .def_property_readonly("complex", py::overload_cast<>(&TubeScene::complex),
                             py::return_value_policy::reference_internal)
      .def_property_readonly("mechanics", py::overload_cast<>(&TubeScene::mechanics),
                             py::return_value_policy::reference_internal)
      .def_property_readonly("gap", &TubeScene::gap)
      .def(
          "run",
          [](TubeScene& scene, py::object frame, std::int64_t every) {
            TubeScene::Frame f;
            // Frames are where Ctrl-C is noticed; without a callback, a check alone.
            f = [frame](const TubeScene& s, TubeScene::Phase p) {
              py::gil_scoped_acquire gil;
              if (!frame.is_none()) frame(std::string(name(p)), s.mechanics().steps(), s.mechanics().time());
              if (PyErr_CheckSignals() != 0) throw py::error_already_set();
            };
            TubeSummary s;
            {
              py::gil_scoped_release release;
              s = scene.run(f, every);
            }
            Dict out = summary_dict(s, scene.options().fold.dimension);
            out["text"] = describe(s, scene.options());
            return out;
          },
          py::arg("frame"), py::arg("every"));
}

}  // namespace topocoll::python
