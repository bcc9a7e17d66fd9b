#include <cstring>

#include "binding.hpp"

namespace topocoll::python {

namespace {
/// Sets the Python error from a C++ message, which may quote bytes of a damaged file
/// that are not UTF-8: PyErr_SetString would then raise UnicodeDecodeError instead.
void set_error(PyObject* type, const char* message) {
  PyObject* text =
      PyUnicode_DecodeUTF8(message, static_cast<Py_ssize_t>(std::strlen(message)), "backslashreplace");
  if (!text) return;  // the decode error stays set
  PyErr_SetObject(type, text);
  Py_DECREF(text);
}
}  // namespace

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
      set_error(field_type_error.ptr(), e.what());
    } catch (const TopologyError& e) {
      set_error(topology_error.ptr(), e.what());
    } catch (const ValueError& e) {
      set_error(PyExc_ValueError, e.what());
    } catch (const KeyError& e) {
      set_error(PyExc_KeyError, e.what());
    } catch (const IndexError& e) {
      set_error(PyExc_IndexError, e.what());
    } catch (const IoError& e) {
      set_error(PyExc_OSError, e.what());
    } catch (const RenderError& e) {
      set_error(render_error.ptr(), e.what());
    } catch (const NumericalError& e) {
      set_error(PyExc_FloatingPointError, e.what());
    } catch (const ResourceError& e) {
      set_error(PyExc_MemoryError, e.what());
    }
  });
}

}  // namespace topocoll::python
