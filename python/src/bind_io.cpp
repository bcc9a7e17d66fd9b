#include "binding.hpp"

namespace topocoll::python {

void bind_io(py::module_& m) {
  m.def(
      "save", [](const Complex& c, const std::string& path) { save(c, path); }, py::arg("complex"),
      py::arg("path"), py::call_guard<py::gil_scoped_release>());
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
