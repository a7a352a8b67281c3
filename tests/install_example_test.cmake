# ctest install_and_embed_example: installs this build into a fresh prefix, builds
# examples/embed against the installed package (find_package(stereoloop) + stereoloop::core
# only) and runs it; also checks the installed CLI (with its plotting scripts), the Python module
# and the pkg-config file.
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
          bin/stereoloop share/stereoloop/plots/_common.py share/stereoloop/plots/sweep.py
          share/stereoloop/plots/compare_pareto.py)
  if(NOT EXISTS "${prefix}/${f}")
    message(FATAL_ERROR "not installed: ${prefix}/${f}")
  endif()
endforeach()

# The example sees nothing of the build tree: no plugin path, only the prefix.
set(ENV{STEREOLOOP_PLUGIN_PATH} "")
# A sanitized package needs its consumers to link the sanitizer runtime too, that of the
# compiler that built it.
set(example_flags "")
if(COMPILER)
  list(APPEND example_flags "-DCMAKE_CXX_COMPILER=${COMPILER}")
endif()
if(SANITIZE)
  list(APPEND example_flags "-DCMAKE_CXX_FLAGS=-fsanitize=${SANITIZE}"
       "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=${SANITIZE} ${SANITIZER_EXTRA_LINK_FLAGS}")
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

# The installed CLI draws with the installed scripts (share/stereoloop/plots beside
# lib/libstereoloop.so), not with the source tree's: without the installed sweep.py it says so.
unset(ENV{STEREOLOOP_PLOTS})
set(plots "${prefix}/share/stereoloop/plots")
set(sweep_args sweep --scene synthetic:width=160,height=120 --matcher opencv-bm
    --set numDisparities=32 --set blockSize=11 --actuator uniquenessRatio=0:20:10 --metric density)
run("${prefix}/bin/stereoloop" ${sweep_args} --out "${WORK_DIR}/sweep")
if(NOT EXISTS "${WORK_DIR}/sweep/sweep.png" OR run_output MATCHES "warning")
  message(FATAL_ERROR "the installed CLI drew no sweep.png:\n${run_output}")
endif()
file(RENAME "${plots}/sweep.py" "${plots}/sweep.py.moved")
run("${prefix}/bin/stereoloop" ${sweep_args} --out "${WORK_DIR}/sweep-without-script")
file(RENAME "${plots}/sweep.py.moved" "${plots}/sweep.py")
if(NOT run_output MATCHES "no plotting script '${plots}/sweep.py'")
  message(FATAL_ERROR "the installed CLI did not look for ${plots}/sweep.py:\n${run_output}")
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
       "assert stereoloop.plots_dir() == '${plots}', stereoloop.plots_dir()\n"
       "stereoloop.plot('sweep', '${WORK_DIR}/sweep/sweep.csv', '${WORK_DIR}/py_sweep.png',\n"
       "                metric=[('density', '%', 'maximize')])\n"
       "print(stereoloop.__file__)\n")
  run("${PYTHON}" "${WORK_DIR}/import_check.py")
  if(NOT run_output MATCHES "${prefix}")
    message(FATAL_ERROR "imported stereoloop from elsewhere: ${run_output}")
  endif()
  if(NOT EXISTS "${WORK_DIR}/py_sweep.png")
    message(FATAL_ERROR "stereoloop.plot() of the installed module drew no PNG")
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
