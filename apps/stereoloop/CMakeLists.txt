# The CLI's commands and helpers are a static library, so that the fuzz targets (fuzz/) and the
# tests can call its parsers (experiment files, --actuator, --roi, --shard, --config) directly;
# main.cc alone makes the executable.
file(GLOB STEREOLOOP_CLI_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cc")
list(FILTER STEREOLOOP_CLI_SOURCES EXCLUDE REGEX "(_test|/main)\\.cc$")
add_library(stereoloop_cli_lib STATIC ${STEREOLOOP_CLI_SOURCES})
target_include_directories(stereoloop_cli_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stereoloop_cli_lib PUBLIC
  stereoloop::plugins OpenCV::imgproc OpenCV::imgcodecs CLI11::CLI11
  nlohmann_json::nlohmann_json yaml-cpp TBB::tbb)

add_executable(stereoloop_cli main.cc)
set_target_properties(stereoloop_cli PROPERTIES OUTPUT_NAME stereoloop)
target_link_libraries(stereoloop_cli PRIVATE stereoloop_cli_lib)
