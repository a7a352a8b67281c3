# The CLI's commands and helpers are a static library, so that the fuzz targets (fuzz/) and the
# tests can call its parsers (experiment files, --actuator, --roi, --shard, --config) directly;
# main.cc alone makes the executable.
file(GLOB STEREOLOOP_CLI_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cc")
list(FILTER STEREOLOOP_CLI_SOURCES EXCLUDE REGEX "(_test|/main|/plot)\\.cc$")

# The plot runner (plot.h) is a library of its own, without CLI11: the CLI and the Python module
# draw their plots through it, with the scripts of plots/ (the source tree's from a build tree,
# <libdir>/<relative path> from an installed libstereoloop.so; PlotsFolder() in plot.h).
file(RELATIVE_PATH _sl_plots_from_libdir "${CMAKE_INSTALL_FULL_LIBDIR}"
     "${CMAKE_INSTALL_PREFIX}/${STEREOLOOP_INSTALL_PLOTDIR}")
add_library(stereoloop_plot STATIC plot.cc)
target_include_directories(stereoloop_plot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stereoloop_plot PUBLIC stereoloop::core)
target_compile_definitions(stereoloop_plot PRIVATE
  STEREOLOOP_SOURCE_PLOTS_DIR="${PROJECT_SOURCE_DIR}/plots"
  STEREOLOOP_BUILD_LIBRARY_DIR="$<TARGET_FILE_DIR:stereoloop_core>"
  STEREOLOOP_INSTALLED_PLOTS_DIR="${_sl_plots_from_libdir}")

add_library(stereoloop_cli_lib STATIC ${STEREOLOOP_CLI_SOURCES})
target_include_directories(stereoloop_cli_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stereoloop_cli_lib PUBLIC
  stereoloop_plot stereoloop::plugins OpenCV::imgproc OpenCV::imgcodecs CLI11::CLI11
  nlohmann_json::nlohmann_json yaml-cpp TBB::tbb)

add_executable(stereoloop_cli main.cc)
set_target_properties(stereoloop_cli PROPERTIES OUTPUT_NAME stereoloop)
target_link_libraries(stereoloop_cli PRIVATE stereoloop_cli_lib)
