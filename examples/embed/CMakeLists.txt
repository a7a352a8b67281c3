# An outside project that uses an installed stereoloop:
#   cmake -S examples/embed -B build-embed-example -DCMAKE_PREFIX_PATH=/path/to/prefix
#   cmake --build build-embed-example && build-embed-example/embed_example
cmake_minimum_required(VERSION 3.25)
project(stereoloop_embed_example LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(stereoloop 0.1 REQUIRED)

add_executable(embed_example main.cc)
target_link_libraries(embed_example PRIVATE stereoloop::core)

# The adaptive-vs-plain per-frame benchmark, when Google Benchmark is installed.
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(adaptive_matcher_bench adaptive_matcher_bench.cc)
  target_link_libraries(adaptive_matcher_bench PRIVATE stereoloop::core benchmark::benchmark)
endif()
