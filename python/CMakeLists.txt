find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.12 CONFIG REQUIRED)

# The mechanical binding: one bind_<module>.cpp per C++ module. The Python
# package in python/topocoll/ is the real API.
pybind11_add_module(_core MODULE
  src/module.cpp
  src/caller_lock.cpp
  src/bind_errors.cpp
  src/bind_values.cpp
  src/bind_complex.cpp
  src/bind_io.cpp
  src/bind_dynamics.cpp
  src/bind_rewrite.cpp
  src/bind_patch.cpp
  src/bind_scene.cpp
  src/bind_lang.cpp
  src/bind_render.cpp)
target_link_libraries(_core PRIVATE topocoll_static)
target_compile_options(_core PRIVATE ${topocoll_cxx_flags})
install(TARGETS _core LIBRARY DESTINATION topocoll)
if(NOT SKBUILD)
  # In a plain build tree the module sits in an importable copy of the package
  # (PYTHONPATH=<build>/python): the sanitizer job tests it there, and a pip build
  # given TOPOCOLL_PREBUILT_DIR packages it from there.
  set_target_properties(_core PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/topocoll)
  add_custom_target(topocoll_python_sources ALL
    COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/topocoll ${PROJECT_BINARY_DIR}/python/topocoll
    COMMENT "Copying the Python package next to the extension module")
endif()
