#include "binding.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() = "topocoll's C++ engine (private: use the topocoll package)";
  m.attr("__version__") = TOPOCOLL_VERSION;
  topocoll::python::bind_errors(m);
  topocoll::python::bind_values(m);
  topocoll::python::bind_complex(m);
  topocoll::python::bind_io(m);
  topocoll::python::bind_dynamics(m);
  topocoll::python::bind_rewrite(m);
  topocoll::python::bind_patch(m);
  topocoll::python::bind_loop(m);
  topocoll::python::bind_scene(m);
  topocoll::python::bind_lang(m);
  topocoll::python::bind_render(m);
}
