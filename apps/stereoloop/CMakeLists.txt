# The CLI: flags bound onto the engine's option structs, progress and printing; the engine is
# libcore (the loop) and libexperiments (runs, files, experiments). Its code is a static library
# so that the fuzz targets (fuzz/) and the tests can call its flag parsers directly; main.cc
# alone makes the executable.
add_library(stereoloop_cli_lib STATIC
  cli_common.cc
  cmd_compare.cc
  cmd_match.cc
  cmd_plugins.cc
  cmd_sweep.cc
  cmd_train_confidence.cc
  cmd_track.cc
  cmd_tune.cc
  loop_options.cc
  run_flags.cc)
target_include_directories(stereoloop_cli_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stereoloop_cli_lib PUBLIC
  stereoloop::experiments stereoloop::plugins OpenCV::imgproc OpenCV::imgcodecs CLI11::CLI11
  nlohmann_json::nlohmann_json yaml-cpp TBB::tbb)

add_executable(stereoloop_cli main.cc)
set_target_properties(stereoloop_cli PROPERTIES OUTPUT_NAME stereoloop)
target_link_libraries(stereoloop_cli PRIVATE stereoloop_cli_lib)
