find_package(Catch2 2 REQUIRED)
include(Catch)

# One test program per module, mirroring src/<module>.
function(topocoll_test name)
  add_executable(${name} ${ARGN})
  # White-box tests may use the private headers of src/.
  target_link_libraries(${name} PRIVATE topocoll_static Catch2::Catch2WithMain)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/cpp ${PROJECT_SOURCE_DIR}/src)
  target_compile_options(${name} PRIVATE ${topocoll_cxx_flags})
  catch_discover_tests(${name} TEST_PREFIX "${name}: ")
endfunction()

topocoll_test(test_core
  core/test_errors.cpp
  core/test_renaming.cpp
  core/test_thread_pool.cpp)
topocoll_test(test_values
  values/test_field_table.cpp
  values/test_record.cpp
  values/test_values.cpp)
topocoll_test(test_view
  view/test_blocked_rows.cpp
  view/test_csr.cpp
  view/test_neighbors.cpp
  view/test_identified.cpp
  view/test_incident_rows.cpp)
topocoll_test(test_complex
  complex/test_builders.cpp
  complex/test_queries.cpp
  complex/test_topology.cpp
  complex/test_sew.cpp
  complex/test_from_arrays.cpp
  complex/test_cell_handles.cpp
  complex/test_edit.cpp
  complex/test_undo.cpp)
topocoll_test(test_render
  render/test_render.cpp)
topocoll_test(test_io
  io/test_state.cpp
  io/test_time_series.cpp
  io/test_mesh_text.cpp
  io/test_malformed_files.cpp)


# The installed package works for a project of one's own (find_package + link).
add_test(NAME "install: find_package(topocoll) from examples/consumer"
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DWORK=${PROJECT_BINARY_DIR}/consumer_test -DSANITIZE=${TOPOCOLL_SANITIZE} -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.cmake)

topocoll_test(test_dynamics
  dynamics/test_forces.cpp
  dynamics/test_integrators.cpp
  dynamics/test_precision.cpp
  dynamics/test_spring_updates.cpp)
# The I/O tests break files on purpose with the raw HDF5 API.
target_link_libraries(test_io PRIVATE hdf5::hdf5)
target_compile_definitions(test_io PRIVATE TOPOCOLL_FILE_CORPUS="${PROJECT_SOURCE_DIR}/tests/python/corpus/files")
topocoll_test(test_rewrite
  rewrite/test_compile.cpp
  rewrite/test_patch_compile.cpp
  rewrite/test_match.cpp
  rewrite/test_evaluate.cpp
  rewrite/test_strategies.cpp
  rewrite/test_patch.cpp)
topocoll_test(test_models
  models/test_token.cpp
  models/test_workloads.cpp)
topocoll_test(test_scene
  scene/test_fold_scene.cpp
  scene/test_tube_scene.cpp
  scene/test_growth_scene.cpp)
topocoll_test(test_lang
  lang/test_lang.cpp
  lang/test_error_corpus.cpp
  lang/test_refine.cpp
  lang/test_collections.cpp)
target_compile_definitions(test_lang PRIVATE TOPOCOLL_ERROR_CORPUS="${CMAKE_CURRENT_SOURCE_DIR}/lang/errors"
  TOPOCOLL_EXAMPLES="${PROJECT_SOURCE_DIR}/examples/mgs")
