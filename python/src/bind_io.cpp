#include <array>
#include <cmath>

#include "binding.hpp"

namespace topocoll::python {

namespace {

/// Why a file saved from `c` would not load, or "": numpy views can store what the
/// loader refuses (a symbol id not interned, a cell reference out of range, a
/// non-finite position).
std::string unloadable(const Complex& c) {
  std::string bad = c.values().invalid_stored_value();
  const std::array<const char*, 3> positions{"px", "py", "pz"};
  for (int k = 0; k < c.embedding_dimension() && k < 3 && bad.empty(); ++k) {
    const auto x = c.field(0, positions[static_cast<std::size_t>(k)]).values<const double>();
    for (std::size_t v = 0; v < x.size() && bad.empty(); ++v)
      if (!std::isfinite(x[v]))
        bad = std::string("position ") + positions[static_cast<std::size_t>(k)] + " of vertex " +
              std::to_string(v) + " is not finite (" + std::to_string(x[v]) + ")";
  }
  return bad;
}

}  // namespace

void bind_io(py::module_& m) {
  m.def(
      "save",
      [](const Complex& c, const std::string& path) {
        // Refused here, so that a saved file always loads.
        const std::string bad = unloadable(c);
        if (!bad.empty()) throw ValueError("save '" + path + "': " + bad + "; the file would not load");
        save(c, path);
      },
      py::arg("complex"), py::arg("path"), py::call_guard<py::gil_scoped_release>());
  m.def(
      "load", [](const std::string& path) { return load(path); }, py::arg("path"),
      py::call_guard<py::gil_scoped_release>());
  m.def(
      "read_mesh_text", [](const std::string& path) { return read_mesh_text(path); }, py::arg("path"),
      py::call_guard<py::gil_scoped_release>());
  m.attr("state_format_version") = state_format_version;
  py::class_<TimeSeriesWriter>(m, "TimeSeriesWriter")
      .def(py::init([](const std::string& path, const std::vector<std::pair<int, std::string>>& fields,
                       double flush_seconds) {
             TimeSeriesOptions options;
             options.fields = fields;
             options.flush_seconds = flush_seconds;
             return std::make_unique<TimeSeriesWriter>(path, options);
           }),
           py::arg("path"), py::arg("fields") = std::vector<std::pair<int, std::string>>{},
           py::arg("flush_seconds") = TimeSeriesOptions{}.flush_seconds)
      .def("write", &TimeSeriesWriter::write, py::arg("complex"), py::arg("time"))
      .def("flush", &TimeSeriesWriter::flush)
      .def("close", &TimeSeriesWriter::close)
      .def_property_readonly("frames", &TimeSeriesWriter::frames)
      .def_property_readonly("flushed_frames", &TimeSeriesWriter::flushed_frames)
      .def_property_readonly("topologies", &TimeSeriesWriter::topologies)
      .def_property_readonly("path", [](const TimeSeriesWriter& w) { return w.path().string(); })
      .def_property_readonly("xdmf_path", [](const TimeSeriesWriter& w) { return w.xdmf_path().string(); });
}

}  // namespace topocoll::python
