# Installs topocoll into a scratch prefix, then builds and runs examples/consumer
# against it with find_package, as a user's project would.
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK}/prefix
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(rc)
  message(FATAL_ERROR "cmake --install failed")
endif()
# A library built with sanitizers needs their runtime linked into the program first.
set(sanitize_flags "")
if(SANITIZE)
  set(sanitize_flags -DCMAKE_CXX_FLAGS=-fsanitize=${SANITIZE} -DCMAKE_EXE_LINKER_FLAGS=-fsanitize=${SANITIZE})
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/consumer -B ${WORK}/build -G Ninja
                        -DCMAKE_PREFIX_PATH=${WORK}/prefix -DCMAKE_BUILD_TYPE=Release ${sanitize_flags}
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "configuring the consumer failed")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK}/build RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "building the consumer failed")
endif()
execute_process(COMMAND ${WORK}/build/sheet_summary ${WORK}/tube.h5 RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message("${out}")
if(rc)
  message(FATAL_ERROR "the consumer failed")
endif()
if(NOT out MATCHES "counts 126 267 182 40" OR NOT out MATCHES "tube betti 1 1 0 0" OR NOT out MATCHES "diagonals 364" OR NOT out MATCHES "volume 0 shares a face with 1")
  message(FATAL_ERROR "unexpected output")
endif()
if(NOT EXISTS ${WORK}/tube.h5)
  message(FATAL_ERROR "the consumer wrote no file")
endif()
