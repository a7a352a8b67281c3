cmake_minimum_required(VERSION 3.25)
project(stereoloop VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Closed-loop stereo depth estimation")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

option(STEREOLOOP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(STEREOLOOP_BUILD_BENCHMARKS "Build the Google Benchmark suite (target bench)" ON)
# Where tests find ../shared/data; the STEREOLOOP_DATA environment variable overrides it at run time.
set(STEREOLOOP_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder with the stereo evaluation data (Middlebury, KITTI)")

find_package(OpenCVModules 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d ml)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)

add_compile_options(-Wall -Wextra -Wpedantic)

# Sanitizers for every target: "address,undefined" (ASan + UBSan) or "thread" (TSan); empty = none.
# UBSan stops at the first error (no recovery) so that a test fails rather than prints.
set(STEREOLOOP_SANITIZE "" CACHE STRING "Sanitizers: address,undefined | thread | empty")
# libFuzzer (scripts/fuzz): clang only. The build is the ASan + UBSan build with coverage
# instrumentation on top (-fsanitize=fuzzer-no-link), so that one clang build serves the test suite
# under the sanitizers and the fuzz driver (scripts/test-sanitizers and scripts/fuzz share it); the
# driver alone links libFuzzer (fuzz/CMakeLists.txt).
option(STEREOLOOP_FUZZ "Build the libFuzzer driver stereoloop_fuzz (needs clang; implies ASan + UBSan)" OFF)
# The sanitizers in effect (the install test passes them to the example build): STEREOLOOP_SANITIZE,
# or ASan + UBSan for STEREOLOOP_FUZZ.
set(STEREOLOOP_ACTIVE_SANITIZERS "${STEREOLOOP_SANITIZE}")
if(STEREOLOOP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "STEREOLOOP_FUZZ needs clang (libFuzzer): configure with "
                        "-DCMAKE_CXX_COMPILER=clang++-14, or run scripts/fuzz")
  endif()
  if(STEREOLOOP_SANITIZE AND NOT STEREOLOOP_SANITIZE MATCHES "^(address,undefined|undefined,address)$")
    message(FATAL_ERROR "STEREOLOOP_FUZZ builds with ASan + UBSan; STEREOLOOP_SANITIZE="
                        "'${STEREOLOOP_SANITIZE}' does not go with it (leave it empty)")
  endif()
  set(STEREOLOOP_ACTIVE_SANITIZERS "address,undefined")
endif()
if(STEREOLOOP_ACTIVE_SANITIZERS)
  if(NOT STEREOLOOP_ACTIVE_SANITIZERS MATCHES "^(address,undefined|undefined,address|address|undefined|thread)$")
    message(FATAL_ERROR "STEREOLOOP_SANITIZE='${STEREOLOOP_ACTIVE_SANITIZERS}': use address,undefined, "
                        "address, undefined or thread")
  endif()
  add_compile_options(-fsanitize=${STEREOLOOP_ACTIVE_SANITIZERS} -fno-omit-frame-pointer)
  if(STEREOLOOP_ACTIVE_SANITIZERS MATCHES "undefined")
    add_compile_options(-fno-sanitize-recover=undefined)
  endif()
  add_link_options(-fsanitize=${STEREOLOOP_ACTIVE_SANITIZERS})
  # An interpreter that is not instrumented (the Python tests) must load the runtime first, and
  # libstdc++ with it: the runtime's __cxa_throw interceptor looks the real one up at start-up,
  # before the extension module would bring libstdc++ in (else the first C++ exception aborts).
  # GCC's runtimes are libasan.so / libtsan.so; clang's shared ASan runtime (which carries UBSan's
  # handlers and the coverage callbacks' defaults too) sits in its resource directory.
  set(_runtime_path "")
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    if(STEREOLOOP_ACTIVE_SANITIZERS MATCHES "address")
      execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-resource-dir
                      OUTPUT_VARIABLE _resource_dir OUTPUT_STRIP_TRAILING_WHITESPACE)
      set(_runtime_path "${_resource_dir}/lib/linux/libclang_rt.asan-${CMAKE_SYSTEM_PROCESSOR}.so")
      # Every executable uses that shared runtime too (clang links a static copy by default): the
      # CLI that the preloaded Python tests start would otherwise find two ASan runtimes in one
      # process and refuse to run.
      set(_shared_runtime -shared-libasan "-Wl,-rpath,${_resource_dir}/lib/linux")
      add_link_options(${_shared_runtime})
      # How a consumer of this build's libraries links (the install test's example).
      string(JOIN " " STEREOLOOP_SANITIZER_EXTRA_LINK_FLAGS ${_shared_runtime})
    elseif(STEREOLOOP_ACTIVE_SANITIZERS STREQUAL "thread")
      message(FATAL_ERROR "STEREOLOOP_SANITIZE=thread is set up for GCC (scripts/test-sanitizers)")
    endif()
  else()
    set(_runtime "")
    if(STEREOLOOP_ACTIVE_SANITIZERS MATCHES "address")
      set(_runtime libasan.so)
    elseif(STEREOLOOP_ACTIVE_SANITIZERS STREQUAL "thread")
      set(_runtime libtsan.so)
    endif()
    if(_runtime)
      execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=${_runtime}
                      OUTPUT_VARIABLE _runtime_path OUTPUT_STRIP_TRAILING_WHITESPACE)
    endif()
  endif()
  if(_runtime_path)
    if(NOT EXISTS "${_runtime_path}")
      message(FATAL_ERROR "the sanitizer runtime '${_runtime_path}' is missing: install clang's "
                          "runtime (scripts/setup fuzz) or GCC's (libasan8, libtsan2)")
    endif()
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so
                    OUTPUT_VARIABLE _stdcxx_path OUTPUT_STRIP_TRAILING_WHITESPACE)
    set(STEREOLOOP_SANITIZER_PRELOAD "${_runtime_path}:${_stdcxx_path}")
  endif()
endif()
if(STEREOLOOP_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Output binaries next to each other so the CLI and the tests find plugin modules predictably.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/lib")

# The plotting scripts (plots/) are installed in PREFIX/share/stereoloop/plots; the plot runner
# (apps/stereoloop/plot.cc) finds them relative to the installed libstereoloop.so.
include(GNUInstallDirs)
set(STEREOLOOP_INSTALL_PLOTDIR "${CMAKE_INSTALL_DATADIR}/stereoloop/plots")

# Explicit source lists (stereoloop_listed_sources), checked at the end of this file.
include(StereoloopSources)

add_subdirectory(libcore)
add_subdirectory(plugins)
add_subdirectory(libexperiments)
add_subdirectory(apps/stereoloop)
add_subdirectory(fuzz)
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/python/CMakeLists.txt")
  add_subdirectory(python)
endif()
# Install rules and the CMake package (find_package(stereoloop)).
include(StereoloopInstall OPTIONAL)

if(STEREOLOOP_BUILD_BENCHMARKS AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt")
  add_subdirectory(bench)
endif()

if(STEREOLOOP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# Every .cc file of these folders must be in a source list.
set(_sl_checked_folders libcore/src plugins libexperiments/src apps/stereoloop fuzz)
if(STEREOLOOP_BUILD_TESTS)
  list(APPEND _sl_checked_folders tests)
endif()
stereoloop_check_source_lists(${_sl_checked_folders})
