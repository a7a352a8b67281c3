# Fuzz targets (fuzz_target.h). The target library and the seed writer build with every build,
# so that the test suite runs the seeds and the saved regression inputs; the libFuzzer binary
# needs clang and STEREOLOOP_FUZZ=ON (scripts/fuzz configures build-fuzz/ that way).
file(GLOB STEREOLOOP_FUZZ_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*_target.cc")
add_library(stereoloop_fuzz_targets STATIC
  ${STEREOLOOP_FUZZ_SOURCES} fuzz_target.cc fuzz_input.cc)
target_include_directories(stereoloop_fuzz_targets PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/plugins)
target_link_libraries(stereoloop_fuzz_targets PUBLIC
  stereoloop_cli_lib OpenCV::imgproc OpenCV::imgcodecs OpenCV::calib3d)

add_executable(stereoloop_fuzz_seeds seeds_main.cc)
target_link_libraries(stereoloop_fuzz_seeds PRIVATE stereoloop_fuzz_targets)

if(STEREOLOOP_FUZZ)
  add_executable(stereoloop_fuzz fuzz_main.cc)
  target_link_libraries(stereoloop_fuzz PRIVATE stereoloop_fuzz_targets)
  target_link_options(stereoloop_fuzz PRIVATE -fsanitize=fuzzer)
endif()
