# ctest install_and_embed_example: installs this build into a fresh prefix, builds
# examples/embed against the installed package (find_package(stereoloop) + stereoloop::core
# only) and runs it; also checks the installed CLI and the pkg-config file.
#   cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... -P install_example_test.cmake
foreach(var BUILD_DIR SOURCE_DIR WORK_DIR)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "${var} is not set")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(run_output "${out}${err}" PARENT_SCOPE)
endfunction()

run(${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}")
foreach(f lib/libstereoloop.so lib/stereoloop/plugins/stereoloop-builtins.so
          include/stereoloop/adaptive_matcher.h lib/cmake/stereoloop/stereoloopConfig.cmake
          lib/cmake/stereoloop/stereoloopConfigVersion.cmake lib/pkgconfig/stereoloop.pc
          bin/stereoloop)
  if(NOT EXISTS "${prefix}/${f}")
    message(FATAL_ERROR "not installed: ${prefix}/${f}")
  endif()
endforeach()

# The example sees nothing of the build tree: no plugin path, only the prefix.
set(ENV{STEREOLOOP_PLUGIN_PATH} "")
# A sanitized package needs its consumers to link the sanitizer runtime too.
set(example_flags "")
if(SANITIZE)
  set(example_flags "-DCMAKE_CXX_FLAGS=-fsanitize=${SANITIZE}"
                    "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=${SANITIZE}")
endif()
run(${CMAKE_COMMAND} -S "${SOURCE_DIR}/examples/embed" -B "${WORK_DIR}/build"
    -DCMAKE_BUILD_TYPE=Release "-DCMAKE_PREFIX_PATH=${prefix}" ${example_flags})
run(${CMAKE_COMMAND} --build "${WORK_DIR}/build" --target embed_example -j2)
run("${WORK_DIR}/build/embed_example")
message(STATUS "${run_output}")
if(NOT run_output MATCHES "8 frames, 8 adapted")
  message(FATAL_ERROR "embed_example did not adapt on every frame:\n${run_output}")
endif()

run("${prefix}/bin/stereoloop" plugins)
if(NOT run_output MATCHES "opencv-bm")
  message(FATAL_ERROR "the installed CLI lists no opencv-bm:\n${run_output}")
endif()

# The Python module imports from the prefix and finds the plugins there.
if(PYTHON)
  file(GLOB module "${prefix}/lib/python3/dist-packages/stereoloop*.so")
  if(NOT module)
    message(FATAL_ERROR "the Python module was built but not installed")
  endif()
  set(ENV{PYTHONPATH} "${prefix}/lib/python3/dist-packages")
  if(SANITIZER_PRELOAD)
    set(ENV{LD_PRELOAD} "${SANITIZER_PRELOAD}")
    set(ENV{ASAN_OPTIONS} "detect_leaks=0")
  endif()
  file(WRITE "${WORK_DIR}/import_check.py"
       "import stereoloop\n"
       "plugins = stereoloop.plugins()\n"
       "assert 'opencv-bm' in plugins['matchers'], plugins\n"
       "print(stereoloop.__file__)\n")
  run("${PYTHON}" "${WORK_DIR}/import_check.py")
  if(NOT run_output MATCHES "${prefix}")
    message(FATAL_ERROR "imported stereoloop from elsewhere: ${run_output}")
  endif()
endif()

find_program(PKG_CONFIG pkg-config)
if(PKG_CONFIG)
  set(ENV{PKG_CONFIG_PATH} "${prefix}/lib/pkgconfig")
  run("${PKG_CONFIG}" --cflags --libs stereoloop)
  if(NOT run_output MATCHES "-lstereoloop" OR NOT run_output MATCHES "-I[^ ]*include")
    message(FATAL_ERROR "unexpected pkg-config output: ${run_output}")
  endif()
endif()
