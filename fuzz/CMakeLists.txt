# Fuzz targets (fuzz_target.h). The target library and the seed writer build with every build,
# so that the test suite runs the seeds and the saved regression inputs; the libFuzzer binary
# needs clang and STEREOLOOP_FUZZ=ON (scripts/fuzz configures build-fuzz/ that way).
stereoloop_listed_sources(STEREOLOOP_FUZZ_SOURCES
  calibration_target.cc
  cli_value_target.cc
  confidence_model_target.cc
  config_target.cc
  experiment_target.cc
  fuzz_input.cc
  fuzz_target.cc
  opencv_yaml_target.cc
  pfm_target.cc
  scene_folder_target.cc)
# The libFuzzer driver's main, listed here although only STEREOLOOP_FUZZ builds it.
stereoloop_listed_sources(STEREOLOOP_FUZZ_DRIVER_SOURCES fuzz_main.cc)
add_library(stereoloop_fuzz_targets STATIC ${STEREOLOOP_FUZZ_SOURCES})
target_include_directories(stereoloop_fuzz_targets PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/plugins)
target_link_libraries(stereoloop_fuzz_targets PUBLIC
  stereoloop_cli_lib OpenCV::imgproc OpenCV::imgcodecs OpenCV::calib3d)

add_executable(stereoloop_fuzz_seeds seeds_main.cc)
target_link_libraries(stereoloop_fuzz_seeds PRIVATE stereoloop_fuzz_targets)

if(STEREOLOOP_FUZZ)
  add_executable(stereoloop_fuzz ${STEREOLOOP_FUZZ_DRIVER_SOURCES})
  target_link_libraries(stereoloop_fuzz PRIVATE stereoloop_fuzz_targets)
  target_link_options(stereoloop_fuzz PRIVATE -fsanitize=fuzzer)
endif()
