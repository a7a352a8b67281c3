# The Python module `stereoloop` (pybind11), built when Python 3 development files, numpy and
# pybind11 are present (scripts/setup installs python3-dev, python3-numpy, pybind11-dev).
#
# In the build tree it lands in <build>/python (PYTHONPATH=<build>/python); installed, in
# <prefix>/lib/python3/dist-packages. It links stereoloop::experiments and stereoloop::core
# and gets the built-in plugins from the plugin folder next to libstereoloop.so
# (LoadDefaultPluginModules), the plotting scripts from share/stereoloop/plots.
option(STEREOLOOP_BUILD_PYTHON "Build the Python module (needs Python 3 dev, numpy, pybind11)" ON)
if(NOT STEREOLOOP_BUILD_PYTHON)
  return()
endif()

# Debian's numpy and pybind11 serve the system interpreter; prefer it over one earlier in PATH
# (a pyenv shim, say) unless Python3_EXECUTABLE is given.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 3.8 COMPONENTS Interpreter Development.Module NumPy)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "stereoloop: Python module NOT built (need Python 3 development files, numpy and "
                 "pybind11; install python3-dev python3-numpy pybind11-dev, e.g. scripts/setup)")
  return()
endif()
message(STATUS "stereoloop: Python module for ${Python3_EXECUTABLE} (${Python3_VERSION}), "
               "pybind11 ${pybind11_VERSION}")

# For the install test (tests/install_example_test.cmake): import from the installed prefix.
set(STEREOLOOP_PYTHON_EXECUTABLE "${Python3_EXECUTABLE}" CACHE INTERNAL "")

pybind11_add_module(stereoloop_python MODULE stereoloop_py.cc)
# stereoloop::experiments: the engine the CLI runs too (tune, compare, plots, presets).
target_link_libraries(stereoloop_python PRIVATE stereoloop::experiments OpenCV::imgproc)
target_compile_definitions(stereoloop_python PRIVATE STEREOLOOP_VERSION="${PROJECT_VERSION}")
set_target_properties(stereoloop_python PROPERTIES
  OUTPUT_NAME stereoloop
  LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/python"
  # Installed in <libdir>/python3/dist-packages, two levels below libstereoloop.so.
  INSTALL_RPATH "$ORIGIN/../..")
# The builtins module must exist for the module to find any plugin.
add_dependencies(stereoloop_python stereoloop_builtins_module)

set(STEREOLOOP_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING
    "Where the Python module is installed, relative to the prefix")
install(TARGETS stereoloop_python LIBRARY DESTINATION ${STEREOLOOP_PYTHON_INSTALL_DIR}
  COMPONENT python)

# pytest through ctest, so that `ctest` (scripts/test) covers the bindings.
if(STEREOLOOP_BUILD_TESTS)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest"
                  RESULT_VARIABLE _sl_no_pytest OUTPUT_QUIET ERROR_QUIET)
  if(_sl_no_pytest)
    message(STATUS "stereoloop: no pytest for ${Python3_EXECUTABLE}; the Python tests are not "
                   "registered (install python3-pytest)")
  else()
    enable_testing()
    add_test(NAME python_tests
      COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
              ${CMAKE_CURRENT_SOURCE_DIR}/tests
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set(_environment "PYTHONPATH=${PROJECT_BINARY_DIR}/python;STEREOLOOP_CLI=$<TARGET_FILE:stereoloop_cli>;MPLBACKEND=Agg;STEREOLOOP_PLUGIN_PATH=;PYTHONDONTWRITEBYTECODE=1")
    if(STEREOLOOP_SANITIZER_PRELOAD)
      # The interpreter is not instrumented: the sanitizer runtime goes first, and CPython's own
      # allocations that live until exit are not reported as leaks.
      list(APPEND _environment "LD_PRELOAD=${STEREOLOOP_SANITIZER_PRELOAD}"
           "ASAN_OPTIONS=detect_leaks=0")
    endif()
    set_tests_properties(python_tests PROPERTIES TIMEOUT 900 ENVIRONMENT "${_environment}")
  endif()
endif()
