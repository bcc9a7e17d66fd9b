#pragma once
// An off-screen GL 3.3 core context, with two back ends: OSMesa (Mesa's off-screen
// library) and EGL on Mesa's surfaceless platform, which newer Mesa releases keep
// after dropping OSMesa. Both are opened with dlopen when the first context is made,
// so topocoll builds, links and imports on a machine that has neither.
#include <memory>
#include <string>

namespace topocoll::render {

namespace detail {
struct Gl;
}

enum class Backend : std::uint8_t {
  automatic,  ///< OSMesa, else EGL
  osmesa,
  egl,
};

/// "osmesa", "egl", "auto"; ValueError for another name.
Backend parse_backend(const std::string& name);
std::string backend_name(Backend b);

class Context {
 public:
  /// A context made current on this thread. RenderError when the back end's library
  /// is missing (naming the Debian package to install) or refuses a 3.3 core
  /// context, and when another back end already rendered in this process (OSMesa
  /// and EGL share Mesa's GL dispatch, so a process keeps to the back end of its
  /// first context; automatic then means that one). Rasterizer threads (llvmpipe's LP_NUM_THREADS) are fixed
  /// by the first context of the process: `rasterizer_threads` > 0 sets them if the environment does not.
  static std::unique_ptr<Context> create(Backend backend = Backend::automatic, int rasterizer_threads = 0);
  virtual ~Context();

  Backend backend() const { return backend_; }
  /// GL_VERSION and GL_RENDERER, e.g. "4.5 (Core Profile) Mesa 22.3.6, llvmpipe (...)".
  std::string description() const;
  /// Makes it current on the calling thread (a renderer calls this before drawing).
  virtual void make_current() = 0;
  const detail::Gl& gl() const { return *gl_; }

 protected:
  Context(Backend backend);
  Backend backend_;
  std::unique_ptr<detail::Gl> gl_;
};

}  // namespace topocoll::render
