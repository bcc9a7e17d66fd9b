#include "topocoll/render/renderer.hpp"

#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>

#include "core/check.hpp"
#include "render/gl.hpp"
#include "render/surface.hpp"
#include "topocoll/complex/complex.hpp"
#include "topocoll/view/view.hpp"

namespace topocoll::render {

namespace {

using detail::Gl;
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

constexpr int max_size = 16384;

// Faces: the colour of each comes from buffer textures indexed by gl_PrimitiveID
// (triangle -> face -> colour or id), so the vertices stay shared between faces and
// a colour change uploads no geometry. Flat shading from the screen-space
// derivatives of the eye position, lit from the eye on both sides.
const char* face_vertex_shader = R"(#version 330 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec4 vertex_color;
uniform mat4 view;
uniform mat4 projection;
out vec3 eye;
out vec4 color_at_vertex;
void main() {
  vec4 e = view * vec4(position, 1.0);
  eye = e.xyz;
  color_at_vertex = vertex_color;
  gl_Position = projection * e;
}
)";

const char* face_fragment_shader = R"(#version 330 core
in vec3 eye;
in vec4 color_at_vertex;
uniform usamplerBuffer triangle_face;
uniform samplerBuffer face_color;
uniform usamplerBuffer face_id;
uniform int mode;  // 0: a colour per face, 1: per vertex, 2: the id buffer
uniform int orthographic;
out vec4 color;
void main() {
  int f = int(texelFetch(triangle_face, gl_PrimitiveID).r);
  if (mode == 2) {
    uint id = texelFetch(face_id, f).r;
    color = vec4(float(id & 255u), float((id >> 8) & 255u), float((id >> 16) & 255u),
                 float((id >> 24) & 255u)) / 255.0;
    return;
  }
  vec4 base = mode == 1 ? color_at_vertex : texelFetch(face_color, f);
  vec3 n = normalize(cross(dFdx(eye), dFdy(eye)));
  // A light at the eye and a key light from the upper left, both two-sided.
  float head = abs(dot(n, orthographic == 1 ? vec3(0.0, 0.0, 1.0) : normalize(-eye)));
  float key = abs(dot(n, normalize(vec3(-0.45, 0.75, 0.5))));
  color = vec4(base.rgb * (0.3 + 0.4 * head + 0.35 * key), base.a);
}
)";

const char* line_vertex_shader = R"(#version 330 core
layout(location = 0) in vec3 position;
uniform mat4 view;
uniform mat4 projection;
uniform float point_size;
void main() {
  gl_Position = projection * (view * vec4(position, 1.0));
  gl_PointSize = point_size;
}
)";

const char* line_fragment_shader = R"(#version 330 core
uniform samplerBuffer line_color;
uniform int per_line;
uniform vec4 flat_color;
out vec4 color;
void main() {
  color = per_line == 1 ? texelFetch(line_color, gl_PrimitiveID) : flat_color;
}
)";

GLuint compile_shader(const Gl& gl, GLenum kind, const char* source) {
  const GLuint s = gl.CreateShader(kind);
  gl.ShaderSource(s, 1, &source, nullptr);
  gl.CompileShader(s);
  GLint ok = 0;
  gl.GetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    gl.GetShaderInfoLog(s, sizeof log, nullptr, log);
    gl.DeleteShader(s);
    TC_FAIL(RenderError, "a renderer shader did not compile: " << log);
  }
  return s;
}

GLuint link_program(const Gl& gl, const char* vertex, const char* fragment) {
  const GLuint v = compile_shader(gl, GL_VERTEX_SHADER, vertex);
  const GLuint f = compile_shader(gl, GL_FRAGMENT_SHADER, fragment);
  const GLuint p = gl.CreateProgram();
  gl.AttachShader(p, v);
  gl.AttachShader(p, f);
  gl.LinkProgram(p);
  gl.DeleteShader(v);
  gl.DeleteShader(f);
  GLint ok = 0;
  gl.GetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    gl.GetProgramInfoLog(p, sizeof log, nullptr, log);
    gl.DeleteProgram(p);
    TC_FAIL(RenderError, "a renderer program did not link: " << log);
  }
  return p;
}

// -- Camera matrices (column-major floats, as GL reads them) -----------------------
using Mat4 = std::array<double, 16>;

Vec3 sub(const Vec3& a, const Vec3& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
double norm(const Vec3& a) {
  return std::sqrt(dot(a, a));
}
Vec3 scaled(const Vec3& a, double s) {
  return {a[0] * s, a[1] * s, a[2] * s};
}
Vec3 unit(const Vec3& a, const char* what) {
  const double n = norm(a);
  TC_REQUIRE(std::isfinite(n) && n > 0, ValueError,
             "camera: " << what << " must be a finite non-zero vector");
  return scaled(a, 1.0 / n);
}

Mat4 look_at(const Vec3& eye, const Vec3& target, Vec3 up) {
  const Vec3 f = unit(sub(target, eye), "position - target");
  Vec3 s = cross(f, up);
  if (norm(s) < 1e-9 * norm(up)) {  // looking along up: any perpendicular will do
    up = std::abs(f[2]) < 0.9 ? Vec3{0, 0, 1} : Vec3{0, 1, 0};
    s = cross(f, up);
  }
  s = unit(s, "up");
  const Vec3 u = cross(s, f);
  return {s[0], u[0], -f[0], 0, s[1],         u[1],         -f[1],       0,
          s[2], u[2], -f[2], 0, -dot(s, eye), -dot(u, eye), dot(f, eye), 1};
}

std::array<float, 16> as_floats(const Mat4& m) {
  std::array<float, 16> out{};
  for (std::size_t k = 0; k < 16; ++k) out[k] = static_cast<float>(m[k]);
  return out;
}

struct Frame {
  Camera camera;  ///< explicit: position and target set
  Mat4 view{}, projection{};
};

/// Where a camera looking from `direction` at `target` sees the whole box, a little
/// margin around it: each corner at view-space offsets (x, y, z) from the target
/// (z towards the camera) needs a distance of z + max(|x| / tan fx, |y| / tan fy).
Vec3 fitted_position(const Camera& c, const Vec3& target, const Vec3& lo, const Vec3& hi, double half_fov,
                     double aspect) {
  const Vec3 back = unit(c.direction, "direction");
  const Mat4 axes =
      look_at(Vec3{target[0] + back[0], target[1] + back[1], target[2] + back[2]}, target, c.up);
  const double ty = std::tan(half_fov), tx = ty * aspect;
  double distance = 0;
  for (int k = 0; k < 8; ++k) {
    const Vec3 corner{k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]};
    const Vec3 o = sub(corner, target);
    const double x = axes[0] * o[0] + axes[4] * o[1] + axes[8] * o[2];
    const double y = axes[1] * o[0] + axes[5] * o[1] + axes[9] * o[2];
    const double z = axes[2] * o[0] + axes[6] * o[1] + axes[10] * o[2];
    distance = std::max(distance, z + 1.08 * std::max(std::abs(x) / tx, std::abs(y) / ty));
  }
  distance = std::max(distance, 1e-6);
  return Vec3{target[0] + back[0] * distance, target[1] + back[1] * distance, target[2] + back[2] * distance};
}

Frame frame_for(const Camera& c, const detail::Positions& p, int width, int height) {
  TC_REQUIRE(c.fov_degrees > 0 && c.fov_degrees < 180, ValueError,
             "camera: fov_degrees = " << c.fov_degrees << " (0 to 180, exclusive)");
  const Vec3 lo = p.any ? Vec3{p.lo[0], p.lo[1], p.lo[2]} : Vec3{-1, -1, -1};
  const Vec3 hi = p.any ? Vec3{p.hi[0], p.hi[1], p.hi[2]} : Vec3{1, 1, 1};
  const Vec3 centre = scaled(Vec3{lo[0] + hi[0], lo[1] + hi[1], lo[2] + hi[2]}, 0.5);
  const double radius = std::max(0.5 * norm(sub(hi, lo)), 1e-6);
  const double aspect = static_cast<double>(width) / height;
  const double half_fov = 0.5 * c.fov_degrees * 3.14159265358979323846 / 180.0;
  Frame f;
  f.camera = c;
  if (!f.camera.target) f.camera.target = centre;
  if (!f.camera.position) f.camera.position = fitted_position(c, *f.camera.target, lo, hi, half_fov, aspect);
  for (const Vec3* v :
       {static_cast<const Vec3*>(&*f.camera.position), static_cast<const Vec3*>(&*f.camera.target), &c.up})
    for (double x : *v) TC_REQUIRE(std::isfinite(x), ValueError, "camera: positions must be finite");
  f.view = look_at(*f.camera.position, *f.camera.target, c.up);
  const double d = norm(sub(*f.camera.position, centre));
  // Orthographic views may put the near plane behind the camera; perspective ones not.
  const double near = c.projection == Camera::Projection::orthographic
                          ? d - 1.5 * radius
                          : std::max(d - 1.5 * radius, 1e-4 * (d + radius));
  const double far = d + 1.5 * radius;
  Mat4 m{};
  if (c.projection == Camera::Projection::perspective) {
    const double t = 1.0 / std::tan(half_fov);
    m = {t / aspect,
         0,
         0,
         0,
         0,
         t,
         0,
         0,
         0,
         0,
         (far + near) / (near - far),
         -1,
         0,
         0,
         2 * far * near / (near - far),
         0};
  } else {
    // What a perspective camera shows at the target's distance.
    const double half_h =
        std::max(norm(sub(*f.camera.position, *f.camera.target)) * std::tan(half_fov), 1e-12);
    const double half_w = half_h * aspect;
    m = {1 / half_w,
         0,
         0,
         0,
         0,
         1 / half_h,
         0,
         0,
         0,
         0,
         -2 / (far - near),
         0,
         0,
         0,
         -(far + near) / (far - near),
         1};
  }
  // Row 0 of the framebuffer is the top of the picture: what glReadPixels returns
  // first, so a frame needs no flip.
  for (int col = 0; col < 4; ++col)
    m[static_cast<std::size_t>(4 * col + 1)] = -m[static_cast<std::size_t>(4 * col + 1)];
  f.projection = m;
  return f;
}

void check_size(int width, int height) {
  TC_REQUIRE(width >= 1 && height >= 1 && width <= max_size && height <= max_size, ValueError,
             "render: size " << width << " x " << height << " (each from 1 to " << max_size << ")");
}

}  // namespace

Camera Camera::orbited(double azimuth_degrees, double elevation_degrees) const {
  Camera c = *this;
  const double a = azimuth_degrees * 3.14159265358979323846 / 180.0;
  const double e = elevation_degrees * 3.14159265358979323846 / 180.0;
  const Vec3 k = unit(up, "up");
  auto rotate = [](const Vec3& v, const Vec3& axis, double angle) {  // Rodrigues' formula
    const Vec3 kxv = cross(axis, v);
    const double kv = dot(axis, v);
    return Vec3{v[0] * std::cos(angle) + kxv[0] * std::sin(angle) + axis[0] * kv * (1 - std::cos(angle)),
                v[1] * std::cos(angle) + kxv[1] * std::sin(angle) + axis[1] * kv * (1 - std::cos(angle)),
                v[2] * std::cos(angle) + kxv[2] * std::sin(angle) + axis[2] * kv * (1 - std::cos(angle))};
  };
  Vec3 d = position && target ? sub(*position, *target) : direction;
  d = rotate(d, k, a);
  const Vec3 side = cross(k, d);
  if (norm(side) > 1e-12 * norm(d)) d = rotate(d, unit(side, "side"), -e);
  if (position && target)
    c.position = Vec3{(*target)[0] + d[0], (*target)[1] + d[1], (*target)[2] + d[2]};
  else
    c.direction = d;
  return c;
}

struct Renderer::State {
  std::unique_ptr<Context> context;
  GLuint faces = 0, lines = 0;  // programs
  GLuint vao = 0;
  GLuint positions = 0, vertex_colors = 0, triangles = 0, line_indices = 0;
  GLuint buffers[4] = {};   // texture buffers' storage: triangle_face, face_color, face_id, line_color
  GLuint textures[4] = {};  // and their textures
  GLuint fbo = 0, color_rb = 0, depth_rb = 0;
  int fbo_width = 0, fbo_height = 0;
  GLint max_texture_buffer = 0;
  // The surface of the last complex drawn, while its topology is unchanged: its
  // view is held, so no other complex's view can take its address.
  std::shared_ptr<const View> last_view;
  detail::SurfaceTopology topology;
  Camera last_camera;
  std::vector<std::string> warnings;
  FrameTimes times;

  const Gl& gl() const { return context->gl(); }

  explicit State(Backend backend, int threads) : context(Context::create(backend, threads)) {
    const Gl& g = gl();
    faces = link_program(g, face_vertex_shader, face_fragment_shader);
    lines = link_program(g, line_vertex_shader, line_fragment_shader);
    g.GenVertexArrays(1, &vao);
    GLuint b[4];
    g.GenBuffers(4, b);
    positions = b[0], vertex_colors = b[1], triangles = b[2], line_indices = b[3];
    g.GenBuffers(4, buffers);
    g.GenTextures(4, textures);
    g.GetIntegerv(GL_MAX_TEXTURE_BUFFER_SIZE, &max_texture_buffer);
    g.check("setting up the renderer");
  }

  ~State() {
    context->make_current();
    const Gl& g = gl();
    g.DeleteTextures(4, textures);
    g.DeleteBuffers(4, buffers);
    const GLuint b[4] = {positions, vertex_colors, triangles, line_indices};
    g.DeleteBuffers(4, b);
    g.DeleteVertexArrays(1, &vao);
    if (fbo) {
      g.DeleteFramebuffers(1, &fbo);
      g.DeleteRenderbuffers(1, &color_rb);
      g.DeleteRenderbuffers(1, &depth_rb);
    }
    g.DeleteProgram(faces);
    g.DeleteProgram(lines);
  }

  void framebuffer(int width, int height) {
    const Gl& g = gl();
    if (fbo && fbo_width == width && fbo_height == height) {
      g.BindFramebuffer(GL_FRAMEBUFFER, fbo);
      return;
    }
    if (!fbo) {
      g.GenFramebuffers(1, &fbo);
      g.GenRenderbuffers(1, &color_rb);
      g.GenRenderbuffers(1, &depth_rb);
    }
    g.BindFramebuffer(GL_FRAMEBUFFER, fbo);
    g.BindRenderbuffer(GL_RENDERBUFFER, color_rb);
    g.RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
    g.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_rb);
    g.BindRenderbuffer(GL_RENDERBUFFER, depth_rb);
    g.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
    g.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb);
    TC_REQUIRE(g.CheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE, RenderError,
               "render: a " << width << " x " << height << " framebuffer is not supported by this GL");
    fbo_width = width, fbo_height = height;
  }

  template <class T>
  void texture_buffer(int slot, const std::vector<T>& data, GLenum format) {
    const Gl& g = gl();
    TC_REQUIRE(data.size() <= static_cast<std::size_t>(max_texture_buffer), RenderError,
               "render: " << data.size() << " cells exceed this GL's texture buffers (" << max_texture_buffer
                          << ")");
    g.BindBuffer(GL_TEXTURE_BUFFER, buffers[slot]);
    // An empty buffer still needs storage for the texture to be complete.
    const T none{};
    g.BufferData(GL_TEXTURE_BUFFER,
                 static_cast<GLsizeiptr>(std::max<std::size_t>(data.size(), 1) * sizeof(T)),
                 data.empty() ? &none : data.data(), GL_DYNAMIC_DRAW);
    g.ActiveTexture(GL_TEXTURE0 + static_cast<GLenum>(slot));
    g.BindTexture(GL_TEXTURE_BUFFER, textures[slot]);
    g.TexBuffer(GL_TEXTURE_BUFFER, format, buffers[slot]);
  }

  template <class T>
  void array_buffer(GLenum target, GLuint buffer, const std::vector<T>& data) {
    gl().BindBuffer(target, buffer);
    gl().BufferData(target, static_cast<GLsizeiptr>(data.size() * sizeof(T)),
                    data.empty() ? nullptr : data.data(), GL_DYNAMIC_DRAW);
  }

  /// Everything but the pixels: the surface, its colours, the buffers; returns the
  /// frame's matrices.
  struct Prepared {
    Frame frame;
    std::size_t triangles = 0, lines = 0, vertices = 0;
    bool per_vertex = false, per_line = false;
  };

  Prepared prepare(const Complex& complex, const Style& style, const Camera& camera, int width, int height,
                   bool ids) {
    check_size(width, height);
    context->make_current();
    auto t0 = Clock::now();
    if (auto view = complex.view(); view != last_view) {
      topology = detail::surface_topology(complex);
      last_view = std::move(view);
    }
    const detail::Positions p = detail::vertex_positions(complex);
    // Only a frame with non-finite vertices copies the surface, leaving their cells out.
    std::optional<detail::Drawn> filtered;
    if (!p.bad.empty()) filtered = detail::without_bad_vertices(complex, topology, p);
    const detail::SurfaceTopology& drawn = filtered ? filtered->kept : topology;
    const detail::Colors colors = detail::surface_colors(complex, topology, drawn.line_edges, style);
    warnings.clear();
    if (filtered) warnings.push_back(filtered->warning);
    Prepared out;
    out.frame = frame_for(camera, p, width, height);
    last_camera = out.frame.camera;
    times.build = ms_since(t0);

    t0 = Clock::now();
    const Gl& g = gl();
    g.BindVertexArray(vao);
    array_buffer(GL_ARRAY_BUFFER, positions, p.xyz);
    g.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
    g.EnableVertexAttribArray(0);
    out.per_vertex = !colors.vertex.empty() && !ids;
    if (out.per_vertex) {
      array_buffer(GL_ARRAY_BUFFER, vertex_colors, colors.vertex);
      g.VertexAttribPointer(1, 4, GL_UNSIGNED_BYTE, GL_TRUE, 0, nullptr);
      g.EnableVertexAttribArray(1);
    }
    texture_buffer(0, drawn.triangle_face, GL_R32UI);
    if (ids) {
      std::vector<std::uint32_t> face_ids(topology.faces.size());
      for (std::size_t k = 0; k < face_ids.size(); ++k)
        face_ids[k] = static_cast<std::uint32_t>(topology.faces[k] + 1);
      texture_buffer(2, face_ids, GL_R32UI);
    } else {
      texture_buffer(1, colors.face, GL_RGBA8);
    }
    out.per_line = !colors.line.empty();
    if (out.per_line && !ids) texture_buffer(3, colors.line, GL_RGBA8);
    out.triangles = drawn.triangles.size() / 3;
    out.lines = drawn.lines.size() / 2;
    out.vertices = static_cast<std::size_t>(complex.count(0));
    array_buffer(GL_ELEMENT_ARRAY_BUFFER, triangles, drawn.triangles);
    array_buffer(GL_ELEMENT_ARRAY_BUFFER, line_indices, drawn.lines);
    g.check("uploading the complex");
    times.upload = ms_since(t0);
    framebuffer(width, height);
    return out;
  }

  void draw(const Prepared& f, const Style& style, bool ids, int width, int height) {
    const Gl& g = gl();
    const auto t0 = Clock::now();
    g.Viewport(0, 0, width, height);
    const Rgba bg = ids ? Rgba{0, 0, 0, 0} : style.background;
    g.ClearColor(bg[0] / 255.0F, bg[1] / 255.0F, bg[2] / 255.0F, bg[3] / 255.0F);
    g.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    g.Enable(GL_DEPTH_TEST);
    g.DepthFunc(GL_LEQUAL);
    const auto view = as_floats(f.frame.view), projection = as_floats(f.frame.projection);
    if (f.triangles > 0) {
      g.UseProgram(faces);
      g.UniformMatrix4fv(g.GetUniformLocation(faces, "view"), 1, GL_FALSE, view.data());
      g.UniformMatrix4fv(g.GetUniformLocation(faces, "projection"), 1, GL_FALSE, projection.data());
      g.Uniform1i(g.GetUniformLocation(faces, "triangle_face"), 0);
      g.Uniform1i(g.GetUniformLocation(faces, "face_color"), 1);
      g.Uniform1i(g.GetUniformLocation(faces, "face_id"), 2);
      g.Uniform1i(g.GetUniformLocation(faces, "mode"), ids ? 2 : f.per_vertex ? 1 : 0);
      g.Uniform1i(g.GetUniformLocation(faces, "orthographic"),
                  f.frame.camera.projection == Camera::Projection::orthographic ? 1 : 0);
      // Faces a little behind their edges, so the lines show on top.
      g.Enable(GL_POLYGON_OFFSET_FILL);
      g.PolygonOffset(1.0F, 1.0F);
      g.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, triangles);
      g.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(3 * f.triangles), GL_UNSIGNED_INT, nullptr);
      g.Disable(GL_POLYGON_OFFSET_FILL);
    }
    if (!ids) {
      g.UseProgram(lines);
      g.UniformMatrix4fv(g.GetUniformLocation(lines, "view"), 1, GL_FALSE, view.data());
      g.UniformMatrix4fv(g.GetUniformLocation(lines, "projection"), 1, GL_FALSE, projection.data());
      g.Uniform1i(g.GetUniformLocation(lines, "line_color"), 3);
      auto flat = [&](const Rgba& c) {
        const float v[4] = {c[0] / 255.0F, c[1] / 255.0F, c[2] / 255.0F, c[3] / 255.0F};
        g.Uniform4fv(g.GetUniformLocation(lines, "flat_color"), 1, v);
      };
      if (f.lines > 0 && (style.edges || f.per_line)) {
        g.Uniform1i(g.GetUniformLocation(lines, "per_line"), f.per_line ? 1 : 0);
        flat(style.edge_color);
        g.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, line_indices);
        g.DrawElements(GL_LINES, static_cast<GLsizei>(2 * f.lines), GL_UNSIGNED_INT, nullptr);
      }
      if (style.points && f.vertices > 0) {
        TC_REQUIRE(std::isfinite(style.point_size) && style.point_size > 0, ValueError,
                   "render: point_size = " << style.point_size << " must be > 0");
        g.Enable(GL_PROGRAM_POINT_SIZE);
        g.Uniform1i(g.GetUniformLocation(lines, "per_line"), 0);
        g.Uniform1f(g.GetUniformLocation(lines, "point_size"), style.point_size);
        flat(style.point_color);
        g.DrawArrays(GL_POINTS, 0, static_cast<GLsizei>(f.vertices));
      }
    }
    g.Finish();
    g.check("drawing");
    times.draw = ms_since(t0);
  }

  void read(std::span<std::uint8_t> out, int width, int height) {
    const auto t0 = Clock::now();
    const Gl& g = gl();
    g.PixelStorei(GL_PACK_ALIGNMENT, 1);
    g.ReadBuffer(GL_COLOR_ATTACHMENT0);
    g.ReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, out.data());
    g.check("reading the pixels back");
    times.readback = ms_since(t0);
  }
};

Renderer::Renderer(Backend backend, int rasterizer_threads)
    : state_(std::make_unique<State>(backend, rasterizer_threads)) {}
Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

void Renderer::render(const Complex& complex, const Style& style, const Camera& camera, int width, int height,
                      std::span<std::uint8_t> rgba) {
  check_size(width, height);
  TC_REQUIRE(
      rgba.size() == static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4, ValueError,
      "render: the output holds " << rgba.size() << " bytes, not " << width << " x " << height << " x 4");
  const auto f = state_->prepare(complex, style, camera, width, height, false);
  state_->draw(f, style, false, width, height);
  state_->read(rgba, width, height);
}

Image Renderer::render(const Complex& complex, const Style& style, const Camera& camera, int width,
                       int height) {
  check_size(width, height);
  Image image;
  image.width = width;
  image.height = height;
  image.rgba.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4);
  render(complex, style, camera, width, height, image.rgba);
  return image;
}

void Renderer::render_ids(const Complex& complex, const Style& style, const Camera& camera, int width,
                          int height, std::span<std::int64_t> ids) {
  check_size(width, height);
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  TC_REQUIRE(ids.size() == n, ValueError, "render_ids: the output holds " << ids.size() << " ids, not " << n);
  const auto f = state_->prepare(complex, style, camera, width, height, true);
  state_->draw(f, style, true, width, height);
  std::vector<std::uint8_t> bytes(4 * n);
  state_->read(bytes, width, height);
  for (std::size_t k = 0; k < n; ++k) {
    std::uint32_t id = 0;
    std::memcpy(&id, &bytes[4 * k], 4);  // little-endian bytes of id + 1, as the shader wrote them
    ids[k] = static_cast<std::int64_t>(id) - 1;
  }
}

const Camera& Renderer::last_camera() const {
  return state_->last_camera;
}
const std::vector<std::string>& Renderer::warnings() const {
  return state_->warnings;
}
const FrameTimes& Renderer::last_times() const {
  return state_->times;
}
std::string Renderer::description() const {
  return state_->context->description();
}
Backend Renderer::backend() const {
  return state_->context->backend();
}

}  // namespace topocoll::render
