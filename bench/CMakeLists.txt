# Benchmarks are opt-in: `cmake --build build/cpp --target benchmarks` (or `make bench`).
add_custom_target(benchmarks)

function(topocoll_bench name)
  add_executable(${name} EXCLUDE_FROM_ALL ${ARGN})
  target_link_libraries(${name} PRIVATE topocoll_static)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/bench)
  target_compile_options(${name} PRIVATE ${topocoll_cxx_flags})
  add_dependencies(benchmarks ${name})
endfunction()

topocoll_bench(bench_build bench_build.cpp)
target_link_libraries(bench_build PRIVATE CGAL::CGAL)  # it builds raw CGAL maps
topocoll_bench(bench_work_precision bench_work_precision.cpp)
topocoll_bench(bench_pattern bench_pattern.cpp)
topocoll_bench(bench_patch bench_patch.cpp)
target_link_libraries(bench_patch PRIVATE CGAL::CGAL)  # the raw CGAL sewing baseline
topocoll_bench(bench_scene bench_scene.cpp)
topocoll_bench(bench_triad bench_triad.cpp)
topocoll_bench(bench_growth bench_growth.cpp)
topocoll_bench(bench_stencil bench_stencil.cpp)
topocoll_bench(bench_implicit bench_implicit.cpp)
topocoll_bench(bench_mgs bench_mgs.cpp)

# The mechanics step with and without the kernels' NaN/Inf check (bench_guard.py
# compares them): the unchecked one compiles its own copy of the kernel sources,
# which the linker takes before the library's.
topocoll_bench(bench_guard bench_guard.cpp)
set(topocoll_kernel_sources ${PROJECT_SOURCE_DIR}/src/dynamics/forces.cpp)
foreach(scheme paper_euler euler symplectic_euler verlet rk4 implicit_euler dopri5)
  list(APPEND topocoll_kernel_sources ${PROJECT_SOURCE_DIR}/src/dynamics/integrators/${scheme}.cpp)
endforeach()
topocoll_bench(bench_guard_unchecked bench_guard.cpp ${topocoll_kernel_sources})
target_compile_definitions(bench_guard_unchecked PRIVATE TOPOCOLL_UNCHECKED_KERNELS)
target_link_libraries(bench_guard_unchecked PRIVATE Eigen3::Eigen)
