// `topocoll render FILE --out frame.png`: a picture of a saved collection (or a mesh
// file), drawn off-screen; and `topocoll movie RUN.xdmf --out run.mp4`, which the
// Python package makes (ffmpeg comes from imageio-ffmpeg there).
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.hpp"

namespace topocoll::cli {

namespace {

struct RenderArgs {
  std::string file, out, color_by, size = "1280x720", view, backend = "auto", colormap = "viridis";
  bool orthographic = false, no_edges = false;
};

/// "WxH", each from 1 to 16384.
std::pair<int, int> parse_size(const std::string& text) {
  const auto x = text.find('x');
  int w = 0, h = 0;
  try {
    if (x == std::string::npos) throw std::invalid_argument("");
    std::size_t used = 0;
    w = std::stoi(text.substr(0, x), &used);
    if (used != x) throw std::invalid_argument("");
    h = std::stoi(text.substr(x + 1), &used);
    if (used != text.size() - x - 1) throw std::invalid_argument("");
  } catch (const std::logic_error&) {
    throw ValueError("--size " + text + ": write WIDTHxHEIGHT, e.g. 1280x720");
  }
  return {w, h};
}

/// "AZIMUTH,ELEVATION" in degrees: the fitted camera turned about the complex.
render::Camera parse_view(const std::string& text, bool orthographic) {
  render::Camera c;
  c.projection =
      orthographic ? render::Camera::Projection::orthographic : render::Camera::Projection::perspective;
  if (text.empty()) return c;
  std::istringstream in(text);
  double azimuth = 0, elevation = 0;
  char comma = 0;
  if (!(in >> azimuth >> comma >> elevation) || comma != ',' || !in.eof())
    throw ValueError("--view " + text + ": write AZIMUTH,ELEVATION in degrees, e.g. 30,20");
  return c.orbited(azimuth, elevation);
}

int render_file(const RenderArgs& a) {
  const auto [w, h] = parse_size(a.size);
  const Complex c = is_mesh_text(a.file) ? read_mesh_text(a.file) : load(a.file);
  render::Style style;
  style.color_by = a.color_by;
  style.colormap = a.colormap;
  style.edges = !a.no_edges;
  render::Renderer r(render::parse_backend(a.backend));
  const render::Image image = r.render(c, style, parse_view(a.view, a.orthographic), w, h);
  for (const auto& warning : r.warnings()) std::cerr << "topocoll render: warning: " << warning << "\n";
  render::save_png(image, a.out);
  std::cout << "wrote " << a.out << " (" << w << " x " << h << ", " << r.description() << ")\n";
  return success;
}

}  // namespace

void add_render(CLI::App& app, Action& action) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* command =
      add_command(app, "render", "Draw a saved collection (or an .obj/.off mesh) into a PNG, off-screen");
  command->add_option("FILE", a->file, "an HDF5 state written by topocoll, or an .obj/.off mesh")
      ->required()
      ->check(CLI::ExistingFile);
  command->add_option("--out", a->out, "the PNG written")->type_name("FILE")->required();
  command->add_option("--color-by", a->color_by,
                      "a field to colour by (numbers: colormap; symbols: categories)");
  command->add_option("--colormap", a->colormap, "viridis, plasma, coolwarm or gray")->capture_default_str();
  command->add_option("--size", a->size, "WIDTHxHEIGHT")->capture_default_str();
  command->add_option("--view", a->view, "AZIMUTH,ELEVATION: turn the fitted camera (degrees)");
  command->add_flag("--orthographic", a->orthographic, "an orthographic camera");
  command->add_flag("--no-edges", a->no_edges, "do not draw the edges");
  command->add_option("--backend", a->backend, "auto, osmesa or egl")->capture_default_str();
  command->callback([a, &action] { action = [a] { return render_file(*a); }; });
}

void add_movie(CLI::App& app, Action& action) {
  struct MovieArgs {
    std::string series, out, color_by, size = "1280x720";
    double fps = 30;
  };
  auto a = std::make_shared<MovieArgs>();
  CLI::App* command =
      add_command(app, "movie",
                  "Every frame of a time series (RUN.xdmf), also after topology changes, into an "
                  ".mp4 or .gif (made by the Python package, with ffmpeg from imageio-ffmpeg)");
  command->add_option("SERIES", a->series, "RUN.xdmf (or its RUN.h5), written by a time series")
      ->required()
      ->check(CLI::ExistingFile);
  command->add_option("--out", a->out, "the movie written: .mp4 or .gif")->type_name("FILE")->required();
  command->add_option("--color-by", a->color_by, "a number field of the vertices or the top cells");
  command->add_option("--size", a->size, "WIDTHxHEIGHT (even for .mp4)")->capture_default_str();
  add_checked(*command, "--fps", a->fps, "frames per second", positive())->capture_default_str();
  command->callback([a, &action] {
    action = [a] {
      (void)parse_size(a->size);
      std::vector<std::string> forwarded{
          a->series, "--out", a->out, "--size", a->size, "--fps", std::to_string(a->fps)};
      if (!a->color_by.empty()) forwarded.insert(forwarded.end(), {"--color-by", a->color_by});
      return run_python_subcommand("movie", forwarded,
                                   "movies are made by the Python package: pip install '.[render]'");
    };
  });
}

}  // namespace topocoll::cli
