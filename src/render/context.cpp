#include "topocoll/render/context.hpp"

#include <dlfcn.h>

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstdlib>
#include <initializer_list>
#include <mutex>
#include <vector>

#include "core/check.hpp"
#include "render/gl.hpp"

namespace topocoll::render {

namespace detail {

void Gl::load(const std::function<void*(const char*)>& lookup) {
#define TOPOCOLL_GL_LOAD(type, name)                 \
  name = reinterpret_cast<type>(lookup("gl" #name)); \
  TC_REQUIRE(name, RenderError, "the GL has no gl" #name " (a GL 3.3 core context was asked for)");
  TOPOCOLL_GL_FUNCTIONS(TOPOCOLL_GL_LOAD)
#undef TOPOCOLL_GL_LOAD
}

void Gl::check(const char* what) const {
  const GLenum e = GetError();
  TC_REQUIRE(e == GL_NO_ERROR, RenderError, what << ": the GL reported error 0x" << std::hex << e);
}

}  // namespace detail

namespace {

/// A shared library opened once for the process and never closed: Mesa's
/// libraries keep threads and atexit handlers that outlive an unload.
void* library(const char* name) {
  static std::mutex lock;
  std::lock_guard<std::mutex> guard(lock);
  return dlopen(name, RTLD_NOW | RTLD_LOCAL);
}

/// The library a back end opens: $variable when set (a build of Mesa elsewhere, as
/// conda installs one), else the system's names in order.
void* back_end_library(const char* variable, std::initializer_list<const char*> names, std::string& tried) {
  if (const char* chosen = std::getenv(variable); chosen && *chosen) {
    tried = std::string(chosen) + " ($" + variable + ")";
    return library(chosen);
  }
  for (const char* n : names) {
    tried += (tried.empty() ? "" : ", ") + std::string(n);
    if (void* lib = library(n)) return lib;
  }
  return nullptr;
}

template <class F>
F symbol(void* lib, const char* name) {
  return reinterpret_cast<F>(dlsym(lib, name));
}

void set_rasterizer_threads(int threads) {
  TC_REQUIRE(threads >= 0 && threads <= 64, ValueError,
             "rasterizer threads = " << threads << " (0: llvmpipe's default, else 1 to 64)");
  if (threads > 0) setenv("LP_NUM_THREADS", std::to_string(threads).c_str(), 0);
}

// -- OSMesa -----------------------------------------------------------------------
// The few declarations of GL/osmesa.h the back end uses (the header comes with
// libosmesa6-dev, which the build does not need).
using OSMesaContext = void*;
using CreateContextAttribs = OSMesaContext (*)(const int* attributes, OSMesaContext share);
using MakeCurrent = unsigned char (*)(OSMesaContext, void* buffer, unsigned type, int width, int height);
using DestroyContext = void (*)(OSMesaContext);
using GetProcAddress = void* (*)(const char* name);
constexpr int osmesa_format = 0x22, osmesa_depth_bits = 0x30, osmesa_stencil_bits = 0x31,
              osmesa_accum_bits = 0x32, osmesa_profile = 0x33, osmesa_core_profile = 0x34,
              osmesa_major = 0x36, osmesa_minor = 0x37;

class OsmesaContext final : public Context {
 public:
  OsmesaContext() : Context(Backend::osmesa) {
    std::string tried;
    void* lib = back_end_library("TOPOCOLL_OSMESA_LIBRARY", {"libOSMesa.so.8", "libOSMesa.so.6"}, tried);
    TC_REQUIRE(lib, RenderError,
               "OSMesa is not installed (tried "
                   << tried
                   << "): apt-get install libosmesa6 (Debian, Ubuntu), or use the EGL "
                      "back end (libegl1, libegl-mesa0)");
    const auto create = symbol<CreateContextAttribs>(lib, "OSMesaCreateContextAttribs");
    make_current_ = symbol<MakeCurrent>(lib, "OSMesaMakeCurrent");
    destroy_ = symbol<DestroyContext>(lib, "OSMesaDestroyContext");
    const auto proc = symbol<GetProcAddress>(lib, "OSMesaGetProcAddress");
    TC_REQUIRE(create && make_current_ && destroy_ && proc, RenderError,
               "libOSMesa lacks OSMesaCreateContextAttribs (Mesa 11.2 or later is needed)");
    const int attributes[] = {osmesa_format,
                              GL_RGBA,
                              osmesa_depth_bits,
                              24,
                              osmesa_stencil_bits,
                              0,
                              osmesa_accum_bits,
                              0,
                              osmesa_profile,
                              osmesa_core_profile,
                              osmesa_major,
                              3,
                              osmesa_minor,
                              3,
                              0};
    context_ = create(attributes, nullptr);
    TC_REQUIRE(context_, RenderError, "OSMesa refused a GL 3.3 core context");
    make_current();
    gl_->load([proc](const char* name) { return proc(name); });
  }
  ~OsmesaContext() override { destroy_(context_); }

  void make_current() override {
    // Drawing goes to framebuffer objects; the window-system buffer is a token one.
    // Released first: OSMesa skips rebinding a context it believes current, which an
    // EGL context made current since (both are Mesa's, on one dispatch) invalidates.
    make_current_(nullptr, nullptr, 0, 0, 0);
    TC_REQUIRE(make_current_(context_, buffer_.data(), GL_UNSIGNED_BYTE, 4, 4), RenderError,
               "OSMesaMakeCurrent failed");
  }

 private:
  OSMesaContext context_ = nullptr;
  MakeCurrent make_current_ = nullptr;
  DestroyContext destroy_ = nullptr;
  std::vector<unsigned char> buffer_ = std::vector<unsigned char>(4 * 4 * 4);
};

// -- EGL (surfaceless) ---------------------------------------------------------------
class EglContext final : public Context {
 public:
  EglContext() : Context(Backend::egl) {
    std::string tried;
    void* lib = back_end_library("TOPOCOLL_EGL_LIBRARY", {"libEGL.so.1"}, tried);
    TC_REQUIRE(lib, RenderError,
               "EGL is not installed (tried " << tried << "): apt-get install libegl1 libegl-mesa0");
    const auto proc = symbol<PFNEGLGETPROCADDRESSPROC>(lib, "eglGetProcAddress");
    TC_REQUIRE(proc, RenderError, "libEGL has no eglGetProcAddress");
    auto egl = [&](const char* name) { return reinterpret_cast<void*>(proc(name)); };
    const auto get_display =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(egl("eglGetPlatformDisplayEXT"));
    const auto initialize = reinterpret_cast<PFNEGLINITIALIZEPROC>(egl("eglInitialize"));
    const auto bind_api = reinterpret_cast<PFNEGLBINDAPIPROC>(egl("eglBindAPI"));
    const auto choose = reinterpret_cast<PFNEGLCHOOSECONFIGPROC>(egl("eglChooseConfig"));
    const auto create = reinterpret_cast<PFNEGLCREATECONTEXTPROC>(egl("eglCreateContext"));
    make_current_ = reinterpret_cast<PFNEGLMAKECURRENTPROC>(egl("eglMakeCurrent"));
    destroy_ = reinterpret_cast<PFNEGLDESTROYCONTEXTPROC>(egl("eglDestroyContext"));
    TC_REQUIRE(get_display && initialize && bind_api && choose && create && make_current_ && destroy_,
               RenderError, "libEGL lacks the surfaceless platform (EGL_MESA_platform_surfaceless)");
    display_ = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    EGLint major = 0, minor = 0;
    TC_REQUIRE(display_ != EGL_NO_DISPLAY && initialize(display_, &major, &minor), RenderError,
               "EGL's surfaceless display did not initialise (is libegl-mesa0 installed?)");
    TC_REQUIRE(bind_api(EGL_OPENGL_API), RenderError, "EGL does not offer desktop OpenGL");
    // The default surface type is a window, which the surfaceless platform has none of.
    const EGLint config_attributes[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
                                        EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint configs = 0;
    TC_REQUIRE(choose(display_, config_attributes, &config, 1, &configs) && configs > 0, RenderError,
               "EGL has no OpenGL configuration");
    const EGLint context_attributes[] = {EGL_CONTEXT_MAJOR_VERSION,
                                         3,
                                         EGL_CONTEXT_MINOR_VERSION,
                                         3,
                                         EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                         EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                         EGL_NONE};
    context_ = create(display_, config, EGL_NO_CONTEXT, context_attributes);
    TC_REQUIRE(context_ != EGL_NO_CONTEXT, RenderError, "EGL refused a GL 3.3 core context");
    make_current();
    gl_->load([proc](const char* name) { return reinterpret_cast<void*>(proc(name)); });
  }
  ~EglContext() override { destroy_(display_, context_); }

  void make_current() override {
    TC_REQUIRE(make_current_(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_), RenderError,
               "eglMakeCurrent failed (surfaceless contexts need EGL_KHR_surfaceless_context)");
  }

 private:
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext context_ = EGL_NO_CONTEXT;
  PFNEGLMAKECURRENTPROC make_current_ = nullptr;
  PFNEGLDESTROYCONTEXTPROC destroy_ = nullptr;
};

}  // namespace

Backend parse_backend(const std::string& name) {
  if (name == "auto" || name == "automatic") return Backend::automatic;
  if (name == "osmesa") return Backend::osmesa;
  if (name == "egl") return Backend::egl;
  TC_FAIL(ValueError, "unknown rendering back end '" << name << "' (auto, osmesa, egl)");
}

std::string backend_name(Backend b) {
  return b == Backend::osmesa ? "osmesa" : b == Backend::egl ? "egl" : "auto";
}

Context::Context(Backend backend) : backend_(backend), gl_(std::make_unique<detail::Gl>()) {}
Context::~Context() = default;

std::string Context::description() const {
  auto text = [&](GLenum what) {
    const auto* s = reinterpret_cast<const char*>(gl_->GetString(what));
    return std::string(s ? s : "?");
  };
  return text(GL_VERSION) + ", " + text(GL_RENDERER);
}

namespace {

/// The back end of the process's first context. OSMesa and EGL share Mesa's GL
/// dispatch: once an EGL context has come and gone, OSMesa contexts of the same
/// process no longer draw, so a process keeps to one back end.
Backend process_backend = Backend::automatic;
std::mutex process_backend_lock;

template <class C>
std::unique_ptr<Context> made(Backend b) {
  auto c = std::make_unique<C>();
  process_backend = b;
  return c;
}

}  // namespace

std::unique_ptr<Context> Context::create(Backend backend, int rasterizer_threads) {
  set_rasterizer_threads(rasterizer_threads);
  std::lock_guard<std::mutex> guard(process_backend_lock);
  if (backend == Backend::automatic && process_backend != Backend::automatic) backend = process_backend;
  TC_REQUIRE(process_backend == Backend::automatic || backend == process_backend, RenderError,
             "this process renders with "
                 << backend_name(process_backend) << "; it cannot also use " << backend_name(backend)
                 << " (OSMesa and EGL share Mesa's GL dispatch: one back end per process)");
  if (backend == Backend::osmesa) return made<OsmesaContext>(Backend::osmesa);
  if (backend == Backend::egl) return made<EglContext>(Backend::egl);
  try {
    return made<OsmesaContext>(Backend::osmesa);
  } catch (const RenderError& osmesa) {
    try {
      return made<EglContext>(Backend::egl);
    } catch (const RenderError& egl) {
      TC_FAIL(RenderError, "no off-screen GL: " << osmesa.what() << "; and " << egl.what());
    }
  }
}

}  // namespace topocoll::render
