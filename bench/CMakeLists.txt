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
