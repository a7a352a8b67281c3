# One test binary for the unit tests that sit beside the code (foo_test.cc next to foo.cc) and the
# end-to-end tests in this folder.
#
# The conformance suites, one per plugin kind, are parameterised over every registered name, so a
# new plugin is tested the moment it registers: controller_conformance_test.cc,
# matcher_conformance_test.cc and scene_source_conformance_test.cc. The list below compiles them
# with the rest, and gtest_discover_tests registers each instantiated case with ctest
# (Every/ControllerContract.*, Every/MatcherContract.*, Every/SceneSourceContract.*,
# Every/FolderSourceContract.*).
include(GoogleTest)

# The unit tests of libcore, the plugins and libexperiments, then this folder's (apps/stereoloop
# has none yet). A .cc file in no list fails the configuration (cmake/StereoloopSources.cmake).
stereoloop_listed_sources(STEREOLOOP_TEST_SOURCES
  ${PROJECT_SOURCE_DIR}/libcore/src/actuator_space_test.cc
  ${PROJECT_SOURCE_DIR}/libcore/src/adaptive_matcher_test.cc
  ${PROJECT_SOURCE_DIR}/libcore/src/confidence_model_test.cc
  ${PROJECT_SOURCE_DIR}/libcore/src/config_test.cc
  ${PROJECT_SOURCE_DIR}/libcore/src/controller_options_test.cc
  ${PROJECT_SOURCE_DIR}/libcore/src/disparity_io_test.cc
  ${PROJECT_SOURCE_DIR}/libcore/src/image_io_test.cc
  ${PROJECT_SOURCE_DIR}/libcore/src/loop_test.cc
  ${PROJECT_SOURCE_DIR}/libcore/src/objective_test.cc
  ${PROJECT_SOURCE_DIR}/libcore/src/observation_test.cc
  ${PROJECT_SOURCE_DIR}/libcore/src/parameter_test.cc
  ${PROJECT_SOURCE_DIR}/libcore/src/pfm_test.cc
  ${PROJECT_SOURCE_DIR}/libcore/src/plant_test.cc
  ${PROJECT_SOURCE_DIR}/libcore/src/sequence_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/controllers/bayes_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/controllers/ceres_surrogate_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/controllers/extremum_seeking_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/controllers/gaussian_process_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/controllers/nlopt_controller_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/controllers/frame_search_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/controllers/sweep_controller_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/matchers/fast_bm_cache_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/matchers/fast_bm_batch_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/matchers/fast_bm_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/matchers/opencv_export_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/matchers/opencv_matchers_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/metrics/density_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/metrics/gt_metrics_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/metrics/confidence_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/metrics/confidence_features_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/metrics/lr_consistency_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/metrics/metric_evaluation_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/metrics/outlier_fraction_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/metrics/p8_metrics_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/metrics/photometric_census_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/metrics/photometric_error_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/metrics/uniqueness_margin_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/metrics/voxel_count_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/scenes/calibration_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/scenes/dataset_scenes_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/scenes/scene_layouts_test.cc
  ${PROJECT_SOURCE_DIR}/plugins/scenes/synthetic_scene_test.cc
  ${PROJECT_SOURCE_DIR}/libexperiments/src/evaluation_journal_test.cc
  ${PROJECT_SOURCE_DIR}/libexperiments/src/job_record_test.cc
  ${PROJECT_SOURCE_DIR}/libexperiments/src/plot_test.cc
  ${PROJECT_SOURCE_DIR}/libexperiments/src/confidence_train_test.cc
  ${PROJECT_SOURCE_DIR}/libexperiments/src/sweep_run_test.cc
  ${PROJECT_SOURCE_DIR}/libexperiments/src/warm_start_test.cc
  bad_input_matrix_test.cc
  cli_test.cc
  compare_cli_test.cc
  config_cli_test.cc
  controller_conformance_test.cc
  degenerate_scenes_test.cc
  fast_bm_parity_test.cc
  fuzz_regression_test.cc
  matcher_conformance_test.cc
  operations_cli_test.cc
  reference_figures_test.cc
  registry_test.cc
  resume_cli_test.cc
  scene_source_conformance_test.cc
  test_main.cc
  test_util.cc
  track_cli_test.cc
  tune_cli_test.cc)

# The CLI's own code comes with stereoloop_cli_lib (through the fuzz targets), so its unit tests
# (apps/stereoloop/*_test.cc) link here too.
add_executable(stereoloop_tests ${STEREOLOOP_TEST_SOURCES})
target_include_directories(stereoloop_tests PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/plugins ${PROJECT_SOURCE_DIR}/libcore/src
  ${PROJECT_SOURCE_DIR}/libexperiments/src)
target_link_libraries(stereoloop_tests PRIVATE
  stereoloop_fuzz_targets stereoloop::plugins OpenCV::imgproc OpenCV::imgcodecs OpenCV::calib3d
  nlohmann_json::nlohmann_json yaml-cpp TBB::tbb Eigen3::Eigen GTest::gtest GTest::gmock)
target_compile_definitions(stereoloop_tests PRIVATE
  STEREOLOOP_DEFAULT_DATA_DIR="${STEREOLOOP_DATA_DIR}"
  STEREOLOOP_CLI_PATH="$<TARGET_FILE:stereoloop_cli>"
  STEREOLOOP_TOY_PLUGIN_DIR="$<TARGET_FILE_DIR:stereoloop_toy_metric>"
  STEREOLOOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(stereoloop_tests stereoloop_cli stereoloop_toy_metric)

# A plugin module built outside libcore and the built-ins, as a third party would: it links only
# stereoloop::core and is loaded at run time from STEREOLOOP_PLUGIN_PATH.
stereoloop_listed_sources(STEREOLOOP_TOY_METRIC_SOURCES plugin_module/toy_metric.cc)
add_library(stereoloop_toy_metric MODULE ${STEREOLOOP_TOY_METRIC_SOURCES})
target_link_libraries(stereoloop_toy_metric PRIVATE stereoloop::core)
set_target_properties(stereoloop_toy_metric PROPERTIES
  PREFIX "" LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/test_plugins")

gtest_discover_tests(stereoloop_tests
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
  DISCOVERY_TIMEOUT 60
  # The label lets scripts/test-sanitizers run the other tests through ctest (-LE gtest) while it
  # runs these inside the binary, in shards.
  PROPERTIES ENVIRONMENT "STEREOLOOP_SOURCE_DIR=${PROJECT_SOURCE_DIR}" LABELS gtest)

# The installed package from the outside: install into a fresh prefix, build examples/embed
# against it, run it (about 30 s; needs the whole build, including the plugin module).
add_test(NAME install_and_embed_example
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DWORK_DIR=${PROJECT_BINARY_DIR}/install-test
          "-DPYTHON=$<$<TARGET_EXISTS:stereoloop_python>:${STEREOLOOP_PYTHON_EXECUTABLE}>"
          "-DSANITIZE=${STEREOLOOP_ACTIVE_SANITIZERS}"
          "-DSANITIZER_PRELOAD=${STEREOLOOP_SANITIZER_PRELOAD}"
          "-DCOMPILER=${CMAKE_CXX_COMPILER}"
          "-DSANITIZER_EXTRA_LINK_FLAGS=${STEREOLOOP_SANITIZER_EXTRA_LINK_FLAGS}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/install_example_test.cmake)
set_tests_properties(install_and_embed_example PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE)
