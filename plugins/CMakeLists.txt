# Built-in plugins, a folder per kind. They meet only through libcore's interfaces and registries.
# NLopt (Debian libnlopt-dev 2.7.1) provides the nlopt:<ALGORITHM> controllers.
find_package(NLopt REQUIRED)
# Ceres (Debian libceres-dev 2.1) fits the ceres-surrogate controller's response surfaces.
find_package(Ceres REQUIRED)

file(GLOB STEREOLOOP_PLUGIN_SOURCES CONFIGURE_DEPENDS
     "${CMAKE_CURRENT_SOURCE_DIR}/matchers/*.cc"
     "${CMAKE_CURRENT_SOURCE_DIR}/metrics/*.cc"
     "${CMAKE_CURRENT_SOURCE_DIR}/scenes/*.cc"
     "${CMAKE_CURRENT_SOURCE_DIR}/controllers/*.cc")
list(APPEND STEREOLOOP_PLUGIN_SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/builtins_marker.cc")
list(FILTER STEREOLOOP_PLUGIN_SOURCES EXCLUDE REGEX "_test\\.cc$")

add_library(stereoloop_builtins STATIC ${STEREOLOOP_PLUGIN_SOURCES})
target_include_directories(stereoloop_builtins PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(stereoloop_builtins
  PUBLIC stereoloop::core
  PRIVATE OpenCV::imgproc OpenCV::imgcodecs OpenCV::calib3d Eigen3::Eigen TBB::tbb
          yaml-cpp nlohmann_json::nlohmann_json NLopt::nlopt Ceres::ceres)

# Consumers link the built-ins whole-archive: every plugin object file is kept although nothing
# references it by name, so its static registrar runs.
add_library(stereoloop_plugins INTERFACE)
add_library(stereoloop::plugins ALIAS stereoloop_plugins)
target_link_libraries(stereoloop_plugins INTERFACE
  "$<LINK_LIBRARY:WHOLE_ARCHIVE,stereoloop_builtins>" stereoloop::core)

# The same built-ins as a loadable module, stereoloop-builtins.so, in the default plugin folder
# next to libstereoloop.so (<libdir>/stereoloop/plugins; DefaultPluginFolder() in
# plugin_module.h). Programs that link only stereoloop::core (an installed package's users, the
# Python module) get the built-ins from it through LoadDefaultPluginModules(); programs that link
# stereoloop::plugins have them already and skip the module.
add_library(stereoloop_builtins_module MODULE builtins_module.cc)
target_link_libraries(stereoloop_builtins_module PRIVATE
  "$<LINK_LIBRARY:WHOLE_ARCHIVE,stereoloop_builtins>" stereoloop::core)
set_target_properties(stereoloop_builtins_module PROPERTIES
  PREFIX "" OUTPUT_NAME stereoloop-builtins
  LIBRARY_OUTPUT_DIRECTORY "${CMAKE_LIBRARY_OUTPUT_DIRECTORY}/stereoloop/plugins"
  # Installed two levels below libstereoloop.so.
  INSTALL_RPATH "$ORIGIN/../..")
