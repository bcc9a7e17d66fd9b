# A program of one's own that uses an installed topocoll:
#   cmake -S examples/consumer -B build/consumer -DCMAKE_PREFIX_PATH=<install prefix>
cmake_minimum_required(VERSION 3.24)
project(topocoll_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(topocoll 0.1 REQUIRED)
add_executable(sheet_summary sheet_summary.cpp)
target_link_libraries(sheet_summary PRIVATE topocoll::topocoll)
