cmake_minimum_required(VERSION 3.24)
# C is enabled because FindHDF5 needs it.
project(topocoll VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Tests, examples and benchmarks are on only when topocoll is the top project
# (and never in a pip build).
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR AND NOT SKBUILD)
  set(topocoll_is_top ON)
else()
  set(topocoll_is_top OFF)
endif()
option(TOPOCOLL_BUILD_TESTS "Build the Catch2 tests" ${topocoll_is_top})
option(TOPOCOLL_BUILD_EXAMPLES "Build the examples" ${topocoll_is_top})
option(TOPOCOLL_BUILD_CLI "Build the topocoll command (a pip build installs it as a script)" ON)
option(TOPOCOLL_BUILD_BENCH "Build the benchmark programs (target: benchmarks)" ${topocoll_is_top})
if(SKBUILD)
  set(topocoll_python_default ON)
else()
  set(topocoll_python_default OFF)
endif()
option(TOPOCOLL_BUILD_PYTHON "Build the Python extension module" ${topocoll_python_default})
option(TOPOCOLL_USE_CCACHE "Compile through ccache when it is installed" ON)
option(TOPOCOLL_WERROR "Treat warnings in topocoll's own code as errors (CI)" OFF)
set(TOPOCOLL_SANITIZE "" CACHE STRING "Sanitizers of a checking build, e.g. address,undefined")
# A pip build given a build tree of this source (make python) packages that tree's
# extension module and command instead of compiling every source a second time.
set(TOPOCOLL_PREBUILT_DIR "" CACHE PATH "A build tree whose Python module and CLI a pip build packages")

if(SKBUILD AND TOPOCOLL_PREBUILT_DIR)
  file(GLOB topocoll_prebuilt_core "${TOPOCOLL_PREBUILT_DIR}/python/topocoll/_core*${CMAKE_SHARED_MODULE_SUFFIX}")
  set(topocoll_prebuilt_cli "${TOPOCOLL_PREBUILT_DIR}/topocoll")
  if(NOT topocoll_prebuilt_core OR NOT EXISTS "${topocoll_prebuilt_cli}")
    message(FATAL_ERROR "TOPOCOLL_PREBUILT_DIR=${TOPOCOLL_PREBUILT_DIR} has no python/topocoll/_core module "
                        "or no topocoll command: build it with TOPOCOLL_BUILD_PYTHON=ON first (make build)")
  endif()
  install(FILES ${topocoll_prebuilt_core} DESTINATION topocoll)
  install(PROGRAMS "${topocoll_prebuilt_cli}" DESTINATION "${SKBUILD_SCRIPTS_DIR}")
  return()
endif()
# Kernels use AVX2 and FMA units (x86-64-v3) when this machine runs them. Not
# -march=native: g++ 12.2 (Debian 12) miscompiles constant vectors when it tunes for
# AVX-512 CPUs (a std::vector{1, 1, 0, 0} came out {1, 1, 1, 1}); see docs/notes.md.
# Turn off to build binaries for older x86-64 machines.
option(TOPOCOLL_X86_64_V3 "Compile for x86-64-v3 (AVX2, FMA) when the host supports it" ON)

if(TOPOCOLL_USE_CCACHE)
  find_program(TOPOCOLL_CCACHE ccache)
  if(TOPOCOLL_CCACHE)
    set(CMAKE_C_COMPILER_LAUNCHER ${TOPOCOLL_CCACHE})
    set(CMAKE_CXX_COMPILER_LAUNCHER ${TOPOCOLL_CCACHE})
  endif()
endif()

find_package(CGAL 5.5 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Threads REQUIRED)
# libpng writes frames; OSMesa and EGL are opened with dlopen when rendering starts,
# so neither is needed to build or link (only their GL headers, from libgl-dev).
find_package(PNG REQUIRED)

# -fno-math-errno and -fno-trapping-math let g++ vectorise loops that call sqrt and
# select between values (nothing here traps on floating-point exceptions; results stay
# IEEE-exact); -ffp-contract=off keeps results identical between the built-in kernels
# and the same arithmetic written elsewhere (no fused multiply-adds).
set(topocoll_cxx_flags -Wall -Wextra -Wno-unused-parameter -fno-math-errno -fno-trapping-math -ffp-contract=off)
if(TOPOCOLL_WERROR)
  list(APPEND topocoll_cxx_flags -Werror)
endif()
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # g++ 12 at -O3 reports -Wrestrict falsely inside libstdc++'s `"literal" + std::string`
  # (GCC bug 105651, fixed in 13).
  list(APPEND topocoll_cxx_flags -Wno-restrict)
endif()
if(TOPOCOLL_SANITIZE)
  # Everything, the extension module included, is instrumented; a failed check stops the run.
  add_compile_options(-fsanitize=${TOPOCOLL_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${TOPOCOLL_SANITIZE})
endif()
if(TOPOCOLL_X86_64_V3)
  include(CheckCXXSourceRuns)
  set(CMAKE_REQUIRED_FLAGS -march=x86-64-v3)
  check_cxx_source_runs("
    #include <immintrin.h>
    int main() { __m256d a = _mm256_set1_pd(1.0); a = _mm256_fmadd_pd(a, a, a); return _mm256_cvtsd_f64(a) == 2.0 ? 0 : 1; }"
    TOPOCOLL_HOST_RUNS_X86_64_V3)
  unset(CMAKE_REQUIRED_FLAGS)
  if(TOPOCOLL_HOST_RUNS_X86_64_V3)
    list(APPEND topocoll_cxx_flags -march=x86-64-v3)
  endif()
endif()

set(topocoll_sources
  src/core/error.cpp
  src/core/renaming.cpp
  src/core/thread_pool.cpp
  src/values/field_type.cpp
  src/values/column.cpp
  src/values/field_table.cpp
  src/values/symbols.cpp
  src/values/record.cpp
  src/values/values.cpp
  src/values/values_edit.cpp
  src/values/symbol_index.cpp
  src/view/csr.cpp
  src/view/view.cpp
  src/view/identified.cpp
  src/complex/backend.cpp
  src/complex/cell_handles.cpp
  src/complex/complex.cpp
  src/complex/dart_plan.cpp
  src/complex/graph_backend.cpp
  src/complex/topology.cpp
  src/complex/builders.cpp
  src/complex/fibers.cpp
  src/core/atomic_path.cpp
  src/io/hdf5_file.cpp
  src/io/state.cpp
  src/io/mesh_text.cpp
  src/render/context.cpp
  src/render/surface.cpp
  src/render/renderer.cpp
  src/render/colormap.cpp
  src/render/png.cpp
  src/io/time_series.cpp
  src/dynamics/integrators.cpp
  src/dynamics/springs.cpp
  src/dynamics/spring_update.cpp
  src/dynamics/forces.cpp
  src/dynamics/stability.cpp
  src/dynamics/stability_table.cpp
  src/dynamics/integrators/step.cpp
  src/dynamics/integrators/paper_euler.cpp
  src/dynamics/integrators/euler.cpp
  src/dynamics/integrators/symplectic_euler.cpp
  src/dynamics/integrators/verlet.cpp
  src/dynamics/integrators/rk4.cpp
  src/dynamics/integrators/implicit_euler.cpp
  src/dynamics/integrators/dopri5.cpp
  src/dynamics/mechanics.cpp
  src/scene/fold_scene.cpp
  src/rewrite/expr.cpp
  src/rewrite/compile/compile_transformation.cpp
  src/rewrite/compile/expr_compiler.cpp
  src/rewrite/compile/program.cpp
  src/rewrite/eval/evaluator.cpp
  src/rewrite/match/match_transformation.cpp
  src/models/transformations.cpp
  src/models/patches.cpp
  src/models/subdivision.cpp
  src/rewrite/compile/compile_patch.cpp
  src/rewrite/match/match_patch.cpp
  src/rewrite/apply/apply_transformation.cpp
  src/rewrite/apply/apply_patch.cpp
  src/scene/tube_scene.cpp
  src/scene/growth_scene.cpp
  src/lang/source.cpp
  src/lang/lexer.cpp
  src/lang/parser.cpp
  src/lang/lower_expr.cpp
  src/lang/lower_trans.cpp
  src/lang/lower_patch.cpp
  src/lang/lower_refine.cpp
  src/lang/program.cpp
  src/lang/run.cpp
  src/lang/gbf.cpp
)

add_library(topocoll_objects OBJECT ${topocoll_sources})
target_include_directories(topocoll_objects
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_options(topocoll_objects PRIVATE ${topocoll_cxx_flags})
target_link_libraries(topocoll_objects PUBLIC Eigen3::Eigen PRIVATE hdf5::hdf5 PNG::PNG Threads::Threads)
target_compile_definitions(topocoll_objects PUBLIC TOPOCOLL_VERSION="${PROJECT_VERSION}")

# The two translation units that instantiate the CGAL map. CGAL's compile flags
# (-frounding-math among them, which stops g++ vectorising the kernels) stay here.
add_library(topocoll_cgal OBJECT src/complex/map_backend_2.cpp src/complex/map_backend_3.cpp)
target_include_directories(topocoll_cgal PRIVATE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src)
target_compile_options(topocoll_cgal PRIVATE ${topocoll_cxx_flags})
target_link_libraries(topocoll_cgal PRIVATE CGAL::CGAL)

# The installed library is shared so that users link topocoll alone: CGAL and
# HDF5 stay private (no CGAL header is part of the public API).
# (A pip build needs only the static library inside the extension module.)
if(SKBUILD)
  set(topocoll_shared_exclude EXCLUDE_FROM_ALL)
endif()
add_library(topocoll SHARED ${topocoll_shared_exclude} $<TARGET_OBJECTS:topocoll_objects> $<TARGET_OBJECTS:topocoll_cgal>)
add_library(topocoll::topocoll ALIAS topocoll)
target_include_directories(topocoll PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(topocoll PUBLIC Eigen3::Eigen PRIVATE CGAL::CGAL hdf5::hdf5 PNG::PNG Threads::Threads ${CMAKE_DL_LIBS})
target_compile_definitions(topocoll PUBLIC TOPOCOLL_VERSION="${PROJECT_VERSION}")
set_target_properties(topocoll PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})

# The same objects as a static library, for the tests and the Python module
# (which must not depend on a shared library at run time).
add_library(topocoll_static STATIC $<TARGET_OBJECTS:topocoll_objects> $<TARGET_OBJECTS:topocoll_cgal>)
target_include_directories(topocoll_static PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(topocoll_static PUBLIC Eigen3::Eigen PRIVATE CGAL::CGAL hdf5::hdf5 PNG::PNG Threads::Threads ${CMAKE_DL_LIBS})
target_compile_definitions(topocoll_static PUBLIC TOPOCOLL_VERSION="${PROJECT_VERSION}")

if(NOT SKBUILD)
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  install(TARGETS topocoll EXPORT topocollTargets
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY include/topocoll DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT topocollTargets NAMESPACE topocoll::
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/topocoll)
  configure_package_config_file(cmake/topocollConfig.cmake.in
    ${PROJECT_BINARY_DIR}/topocollConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/topocoll)
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/topocollConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/topocollConfig.cmake ${PROJECT_BINARY_DIR}/topocollConfigVersion.cmake
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/topocoll)
endif()

if(TOPOCOLL_BUILD_CLI)
  # Static: the command runs wherever it is installed (a wheel's scripts, a prefix).
  find_package(CLI11 CONFIG REQUIRED)
  add_executable(topocoll_cli src/cli/main.cpp src/cli/common.cpp src/cli/scene_commands.cpp
    src/cli/growth_command.cpp src/cli/sweep_command.cpp src/cli/collection_commands.cpp
    src/cli/mgs_commands.cpp
    src/cli/render_commands.cpp)
  set_target_properties(topocoll_cli PROPERTIES OUTPUT_NAME topocoll)
  target_include_directories(topocoll_cli PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(topocoll_cli PRIVATE topocoll_static CLI11::CLI11)
  target_compile_options(topocoll_cli PRIVATE ${topocoll_cxx_flags})
  if(SKBUILD)
    install(TARGETS topocoll_cli RUNTIME DESTINATION "${SKBUILD_SCRIPTS_DIR}")
  else()
    install(TARGETS topocoll_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endif()

if(TOPOCOLL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()

if(TOPOCOLL_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(TOPOCOLL_BUILD_PYTHON)
  add_subdirectory(python)
endif()
