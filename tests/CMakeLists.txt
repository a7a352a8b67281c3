# One test binary for the unit tests that sit beside the code (foo_test.cc next to foo.cc) and the
# end-to-end tests in this folder.
#
# The conformance suites, one per plugin kind, are parameterised over every registered name, so a
# new plugin is tested the moment it registers: controller_conformance_test.cc,
# matcher_conformance_test.cc and scene_source_conformance_test.cc. The glob below compiles them
# with the rest, and gtest_discover_tests registers each instantiated case with ctest
# (Every/ControllerContract.*, Every/MatcherContract.*, Every/SceneSourceContract.*,
# Every/FolderSourceContract.*).
include(GoogleTest)

file(GLOB STEREOLOOP_TEST_SOURCES CONFIGURE_DEPENDS
     "${PROJECT_SOURCE_DIR}/libcore/src/*_test.cc"
     "${PROJECT_SOURCE_DIR}/plugins/*/*_test.cc"
     "${PROJECT_SOURCE_DIR}/libexperiments/src/*_test.cc"
     "${PROJECT_SOURCE_DIR}/apps/stereoloop/*_test.cc"
     "${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc")

# The CLI's own code comes with stereoloop_cli_lib (through the fuzz targets), so its unit tests
# (apps/stereoloop/*_test.cc) link here too.
add_executable(stereoloop_tests ${STEREOLOOP_TEST_SOURCES} test_main.cc test_util.cc)
target_include_directories(stereoloop_tests PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/plugins ${PROJECT_SOURCE_DIR}/libcore/src
  ${PROJECT_SOURCE_DIR}/libexperiments/src)
target_link_libraries(stereoloop_tests PRIVATE
  stereoloop_fuzz_targets stereoloop::plugins OpenCV::imgproc OpenCV::imgcodecs OpenCV::calib3d
  nlohmann_json::nlohmann_json yaml-cpp TBB::tbb GTest::gtest GTest::gmock)
target_compile_definitions(stereoloop_tests PRIVATE
  STEREOLOOP_DEFAULT_DATA_DIR="${STEREOLOOP_DATA_DIR}"
  STEREOLOOP_CLI_PATH="$<TARGET_FILE:stereoloop_cli>"
  STEREOLOOP_TOY_PLUGIN_DIR="$<TARGET_FILE_DIR:stereoloop_toy_metric>"
  STEREOLOOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(stereoloop_tests stereoloop_cli stereoloop_toy_metric)

# A plugin module built outside libcore and the built-ins, as a third party would: it links only
# stereoloop::core and is loaded at run time from STEREOLOOP_PLUGIN_PATH.
add_library(stereoloop_toy_metric MODULE plugin_module/toy_metric.cc)
target_link_libraries(stereoloop_toy_metric PRIVATE stereoloop::core)
set_target_properties(stereoloop_toy_metric PROPERTIES
  PREFIX "" LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/test_plugins")

gtest_discover_tests(stereoloop_tests
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
  DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "STEREOLOOP_SOURCE_DIR=${PROJECT_SOURCE_DIR}")

# The installed package from the outside: install into a fresh prefix, build examples/embed
# against it, run it (about 30 s; needs the whole build, including the plugin module).
add_test(NAME install_and_embed_example
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DWORK_DIR=${PROJECT_BINARY_DIR}/install-test
          "-DPYTHON=$<$<TARGET_EXISTS:stereoloop_python>:${STEREOLOOP_PYTHON_EXECUTABLE}>"
          "-DSANITIZE=${STEREOLOOP_SANITIZE}" "-DSANITIZER_PRELOAD=${STEREOLOOP_SANITIZER_PRELOAD}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/install_example_test.cmake)
set_tests_properties(install_and_embed_example PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE)
