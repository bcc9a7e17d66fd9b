// Off-screen rendering (render::Renderer): frames into numpy arrays the caller owns.
#include "binding.hpp"

namespace topocoll::python {

namespace {

using render::Camera;
using render::Renderer;
using render::Style;

/// A C-contiguous (height, width, channels) array of T, checked.
template <class T>
std::span<T> pixels(py::array_t<T> out, int width, int height, int channels, const char* what) {
  py::buffer_info b = out.request(true);
  const bool shape =
      channels == 1 ? b.ndim == 2 && b.shape[0] == height && b.shape[1] == width
                    : b.ndim == 3 && b.shape[0] == height && b.shape[1] == width && b.shape[2] == channels;
  if (!shape || !(out.flags() & py::array::c_style))
    throw ValueError(std::string(what) + ": the output must be a C-contiguous array of shape (" +
                     std::to_string(height) + ", " + std::to_string(width) +
                     (channels == 1 ? "" : ", " + std::to_string(channels)) + ")");
  return {static_cast<T*>(b.ptr), static_cast<std::size_t>(b.size)};
}

}  // namespace

void bind_render(py::module_& m) {
  py::class_<Camera>(m, "Camera", "A camera (render::Camera): fitted to the complex unless position is set.")
      .def(py::init<>())
      .def_property(
          "projection",
          [](const Camera& c) {
            return c.projection == Camera::Projection::perspective ? "perspective" : "orthographic";
          },
          [](Camera& c, const std::string& p) {
            if (p != "perspective" && p != "orthographic")
              throw ValueError("camera projection '" + p + "' (perspective, orthographic)");
            c.projection =
                p == "perspective" ? Camera::Projection::perspective : Camera::Projection::orthographic;
          })
      .def_readwrite("position", &Camera::position)
      .def_readwrite("target", &Camera::target)
      .def_readwrite("direction", &Camera::direction)
      .def_readwrite("up", &Camera::up)
      .def_readwrite("fov_degrees", &Camera::fov_degrees)
      .def("orbited", &Camera::orbited, py::arg("azimuth_degrees"), py::arg("elevation_degrees") = 0.0);

  py::class_<Style>(m, "Style", "How a frame colours the complex (render::Style).")
      .def(py::init<>())
      .def_readwrite("color_by", &Style::color_by)
      .def_readwrite("color_dim", &Style::color_dim)
      .def_readwrite("colormap", &Style::colormap)
      .def_readwrite("range", &Style::range)
      .def_readwrite("surface", &Style::surface)
      .def_readwrite("missing", &Style::missing)
      .def_readwrite("highlight_color", &Style::highlight_color)
      .def_readwrite("background", &Style::background)
      .def_readwrite("edges", &Style::edges)
      .def_readwrite("edge_color", &Style::edge_color)
      .def_readwrite("points", &Style::points)
      .def_readwrite("point_size", &Style::point_size)
      .def_readwrite("point_color", &Style::point_color)
      .def_readwrite("highlight", &Style::highlight);

  py::class_<Renderer>(m, "Renderer", "An off-screen renderer with its own GL context (render::Renderer).")
      .def(py::init([](const std::string& backend, int threads) {
             return std::make_unique<Renderer>(render::parse_backend(backend), threads);
           }),
           py::arg("backend") = "auto", py::arg("rasterizer_threads") = 0)
      .def(
          "render",
          [](Renderer& r, const Complex& c, const Style& s, const Camera& cam,
             py::array_t<std::uint8_t> out) {
            const auto h = static_cast<int>(out.ndim() > 0 ? out.shape(0) : 0);
            const auto w = static_cast<int>(out.ndim() > 1 ? out.shape(1) : 0);
            const std::span<std::uint8_t> px = pixels(out, w, h, 4, "render");
            py::gil_scoped_release released;
            r.render(c, s, cam, w, h, px);
          },
          py::arg("complex"), py::arg("style"), py::arg("camera"), py::arg("out"))
      .def(
          "render_ids",
          [](Renderer& r, const Complex& c, const Style& s, const Camera& cam,
             py::array_t<std::int64_t> out) {
            const auto h = static_cast<int>(out.ndim() > 0 ? out.shape(0) : 0);
            const auto w = static_cast<int>(out.ndim() > 1 ? out.shape(1) : 0);
            const std::span<std::int64_t> ids = pixels(out, w, h, 1, "render_ids");
            py::gil_scoped_release released;
            r.render_ids(c, s, cam, w, h, ids);
          },
          py::arg("complex"), py::arg("style"), py::arg("camera"), py::arg("out"))
      .def_property_readonly("last_camera", &Renderer::last_camera)
      .def_property_readonly("warnings", &Renderer::warnings)
      .def_property_readonly("last_times",
                             [](const Renderer& r) {
                               const auto& t = r.last_times();
                               py::dict d;
                               d["build"] = t.build;
                               d["upload"] = t.upload;
                               d["draw"] = t.draw;
                               d["readback"] = t.readback;
                               return Dict(d);
                             })
      .def_property_readonly("description", &Renderer::description)
      .def_property_readonly("backend", [](const Renderer& r) { return render::backend_name(r.backend()); });

  m.def(
      "save_png",
      [](py::array_t<std::uint8_t> rgba, const std::string& path, bool alpha) {
        const auto h = static_cast<int>(rgba.ndim() > 0 ? rgba.shape(0) : 0);
        const auto w = static_cast<int>(rgba.ndim() > 1 ? rgba.shape(1) : 0);
        const std::span<std::uint8_t> px = pixels(rgba, w, h, 4, "save_png");
        py::gil_scoped_release released;
        render::save_png(px, w, h, path, alpha);
      },
      py::arg("rgba"), py::arg("path"), py::arg("alpha") = false);
  m.def(
      "load_png",
      [](const std::string& path) {
        render::Image img = render::load_png(path);
        py::array_t<std::uint8_t> out({img.height, img.width, 4});
        std::memcpy(out.mutable_data(), img.rgba.data(), img.rgba.size());
        return out;
      },
      py::arg("path"));
  m.def("colormaps", &render::colormaps);
  m.def("colormap", &render::colormap, py::arg("name"), py::arg("t"));
}

}  // namespace topocoll::python
