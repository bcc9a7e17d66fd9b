#include "binding.hpp"

namespace topocoll::python {

void bind_errors(py::module_& m) {
  // FieldTypeError is a TypeError and a ValueError; TopologyError a ValueError.
  static py::object field_type_error = py::reinterpret_steal<py::object>(PyErr_NewExceptionWithDoc(
      "topocoll._core.FieldTypeError", "A value of the wrong type for a field.",
      py::make_tuple(py::handle(PyExc_TypeError), py::handle(PyExc_ValueError)).release().ptr(), nullptr));
  static py::object topology_error = py::reinterpret_steal<py::object>(PyErr_NewExceptionWithDoc(
      "topocoll._core.TopologyError",
      "An edit or input the combinatorial map cannot hold (non-manifold, non-orientable).", PyExc_ValueError,
      nullptr));
  static py::object render_error = py::reinterpret_steal<py::object>(
      PyErr_NewExceptionWithDoc("topocoll._core.RenderError",
                                "Off-screen rendering is not available (no OSMesa or EGL: the message names "
                                "what to install) or failed.",
                                PyExc_RuntimeError, nullptr));
  m.attr("RenderError") = render_error;
  m.attr("FieldTypeError") = field_type_error;
  m.attr("TopologyError") = topology_error;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const TypeError& e) {
      PyErr_SetString(field_type_error.ptr(), e.what());
    } catch (const TopologyError& e) {
      PyErr_SetString(topology_error.ptr(), e.what());
    } catch (const ValueError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const KeyError& e) {
      PyErr_SetString(PyExc_KeyError, e.what());
    } catch (const IndexError& e) {
      PyErr_SetString(PyExc_IndexError, e.what());
    } catch (const IoError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    } catch (const RenderError& e) {
      PyErr_SetString(render_error.ptr(), e.what());
    } catch (const NumericalError& e) {
      PyErr_SetString(PyExc_FloatingPointError, e.what());
    } catch (const ResourceError& e) {
      PyErr_SetString(PyExc_MemoryError, e.what());
    }
  });
}

}  // namespace topocoll::python
