#pragma once
// Drawing a complex as it is now, off-screen: its surface (the boundary 2-cells of a
// 3-complex, every 2-cell of a 2-complex) flat-shaded, its edges as lines on top,
// optionally its vertices as points, coloured by a field; and an id buffer that
// tells which 2-cell each pixel shows, so tests can check exactly what a camera
// sees without depending on the rasterizer's shading.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "topocoll/core/types.hpp"
#include "topocoll/render/context.hpp"
#include "topocoll/render/image.hpp"

namespace topocoll {
class Complex;
}

namespace topocoll::render {

using Vec3 = std::array<double, 3>;
using Rgba = std::array<std::uint8_t, 4>;

struct Camera {
  enum class Projection : std::uint8_t { perspective, orthographic };
  Projection projection = Projection::perspective;
  /// Unset: looks at the complex's centre from `direction`, far enough to see all of
  /// it (the camera fits the complex).
  std::optional<Vec3> position, target;
  Vec3 direction{1.0, -1.6, 1.2};  ///< from the target towards the camera, when fitting
  Vec3 up{0.0, 0.0, 1.0};
  double fov_degrees = 30.0;  ///< vertical field of view (perspective), in (0, 180)
  /// Turns the camera about the target: azimuth about `up`, then elevation towards it.
  Camera orbited(double azimuth_degrees, double elevation_degrees = 0.0) const;
};

struct Style {
  /// The field the surface is coloured by ("" for none): on the 2-cells, on the
  /// 3-cells (each boundary face takes its 3-cell's value), on the vertices
  /// (interpolated) or on the edges (the lines). A scalar field goes through the
  /// colormap over `range` (default: its finite values' min and max); a symbol
  /// field by category; a bool field highlights where it is true.
  std::string color_by;
  int color_dim = -1;                ///< which dimension's field (-1: the highest that has it)
  std::string colormap = "viridis";  ///< viridis, plasma, coolwarm, gray
  std::optional<std::array<double, 2>> range;
  Rgba surface{200, 200, 205, 255};  ///< without color_by
  Rgba missing{120, 120, 120, 255};  ///< cells whose value is absent or not finite
  Rgba highlight_color{230, 70, 40, 255};
  Rgba background{255, 255, 255, 255};
  bool edges = true;
  Rgba edge_color{30, 30, 35, 255};
  bool points = false;
  float point_size = 4.0F;
  Rgba point_color{20, 20, 20, 255};
  /// Cells drawn in highlight_color: (dimension, id); a 3-cell lights its boundary faces.
  std::vector<std::pair<int, CellId>> highlight;
};

/// Where a frame's time went, in milliseconds.
struct FrameTimes {
  double build = 0;     ///< the surface, edges and colours from the complex (CPU)
  double upload = 0;    ///< buffers to the GL
  double draw = 0;      ///< drawing, to glFinish
  double readback = 0;  ///< the pixels back
};

class Renderer {
 public:
  /// A renderer on its own context (see Context::create); it keeps the context, the
  /// shaders and the buffers across frames.
  explicit Renderer(Backend backend = Backend::automatic, int rasterizer_threads = 0);
  ~Renderer();
  Renderer(Renderer&&) noexcept;
  Renderer& operator=(Renderer&&) noexcept;

  /// Draws the complex into `rgba` (height x width x 4 bytes, top row first).
  /// ValueError for sizes out of 1..16384, an unknown color_by field, a range that
  /// is not finite and increasing; cells with non-finite positions are left out and
  /// named in warnings(). An empty complex gives the background.
  void render(const Complex& complex, const Style& style, const Camera& camera, int width, int height,
              std::span<std::uint8_t> rgba);
  Image render(const Complex& complex, const Style& style, const Camera& camera, int width, int height);
  /// The id buffer: for each pixel (top row first) the 2-cell it shows, -1 for the
  /// background. Edges and points are not drawn into it.
  void render_ids(const Complex& complex, const Style& style, const Camera& camera, int width, int height,
                  std::span<std::int64_t> ids);
  /// The camera the last frame used (a fitted one made explicit).
  const Camera& last_camera() const;
  const std::vector<std::string>& warnings() const;
  const FrameTimes& last_times() const;
  std::string description() const;
  Backend backend() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// The names of the colormaps, and one colormap sampled at t in [0, 1].
std::vector<std::string> colormaps();
Rgba colormap(const std::string& name, double t);

}  // namespace topocoll::render
