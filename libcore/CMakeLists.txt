# libcore: the stereoloop core library (types, registry, loop parts). It knows no concrete plugin.
file(GLOB STEREOLOOP_CORE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc")
list(FILTER STEREOLOOP_CORE_SOURCES EXCLUDE REGEX "_test\\.cc$")

# Shared, so the application, the built-in plugins and dlopen'ed plugin modules share one set of
# registries.
add_library(stereoloop_core SHARED ${STEREOLOOP_CORE_SOURCES})
add_library(stereoloop::core ALIAS stereoloop_core)
set_target_properties(stereoloop_core PROPERTIES
  OUTPUT_NAME stereoloop
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR})
target_include_directories(stereoloop_core
  PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>
  PRIVATE
    ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(stereoloop_core
  PUBLIC OpenCV::core
  PRIVATE OpenCV::imgproc OpenCV::imgcodecs OpenCV::calib3d Eigen3::Eigen TBB::tbb
          nlohmann_json::nlohmann_json yaml-cpp ${CMAKE_DL_LIBS})
