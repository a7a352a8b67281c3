# Install rules and the CMake package of stereoloop: `cmake --install BUILD --prefix PREFIX` puts
#
#   PREFIX/lib/libstereoloop.so*                          the core library (stereoloop::core)
#   PREFIX/lib/stereoloop/plugins/stereoloop-builtins.so  the built-in plugins as a module, found
#                                                         by LoadDefaultPluginModules() relative
#                                                         to libstereoloop.so
#   PREFIX/lib/libstereoloop-experiments.so*              the engine of runs and experiments
#                                                         (stereoloop::experiments)
#   PREFIX/include/stereoloop/*.h                         the public headers (experiments/ too)
#   PREFIX/bin/stereoloop                                 the CLI
#   PREFIX/share/stereoloop/plots/*.py                    the plotting scripts (plots/), found
#                                                         by the CLI and the Python module
#                                                         relative to libstereoloop.so
#   PREFIX/lib/cmake/stereoloop/                          stereoloopConfig.cmake (+ version, targets)
#   PREFIX/lib/pkgconfig/stereoloop.pc                    for pkg-config users
#
# An outside project:  find_package(stereoloop REQUIRED)
#                      target_link_libraries(app PRIVATE stereoloop::core)
#                      (or stereoloop::experiments for experiment files, compare and reports)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(STEREOLOOP_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/stereoloop")
set(STEREOLOOP_INSTALL_PLUGINDIR "${CMAKE_INSTALL_LIBDIR}/stereoloop/plugins")

# Installed binaries find libstereoloop.so next to themselves, wherever the prefix is.
set_target_properties(stereoloop_cli PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
set_target_properties(stereoloop_core PROPERTIES INSTALL_RPATH "$ORIGIN")
set_target_properties(stereoloop_experiments PROPERTIES INSTALL_RPATH "$ORIGIN")

install(TARGETS stereoloop_core stereoloop_experiments EXPORT stereoloopTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime NAMELINK_COMPONENT development
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY "${PROJECT_SOURCE_DIR}/libcore/include/stereoloop"
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT development FILES_MATCHING PATTERN "*.h")
install(DIRECTORY "${PROJECT_SOURCE_DIR}/libexperiments/include/stereoloop"
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT development FILES_MATCHING PATTERN "*.h")
install(TARGETS stereoloop_builtins_module
  LIBRARY DESTINATION ${STEREOLOOP_INSTALL_PLUGINDIR} COMPONENT runtime)
install(TARGETS stereoloop_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
install(DIRECTORY "${PROJECT_SOURCE_DIR}/plots/" DESTINATION ${STEREOLOOP_INSTALL_PLOTDIR}
  COMPONENT runtime FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
# The learned confidence models, found relative to libstereoloop.so (ConfidenceModelFolder()).
install(DIRECTORY "${PROJECT_SOURCE_DIR}/models/" DESTINATION ${CMAKE_INSTALL_DATADIR}/stereoloop/models
  COMPONENT runtime FILES_MATCHING PATTERN "*.yml")

# The exported targets are called stereoloop::core and stereoloop::experiments, as in the build
# tree.
set_target_properties(stereoloop_core PROPERTIES EXPORT_NAME core)
set_target_properties(stereoloop_experiments PROPERTIES EXPORT_NAME experiments)
install(EXPORT stereoloopTargets NAMESPACE stereoloop:: DESTINATION ${STEREOLOOP_INSTALL_CMAKEDIR}
  COMPONENT development)

configure_package_config_file("${PROJECT_SOURCE_DIR}/cmake/stereoloopConfig.cmake.in"
  "${PROJECT_BINARY_DIR}/stereoloopConfig.cmake"
  INSTALL_DESTINATION ${STEREOLOOP_INSTALL_CMAKEDIR}
  PATH_VARS STEREOLOOP_INSTALL_PLUGINDIR)
write_basic_package_version_file("${PROJECT_BINARY_DIR}/stereoloopConfigVersion.cmake"
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES
  "${PROJECT_BINARY_DIR}/stereoloopConfig.cmake"
  "${PROJECT_BINARY_DIR}/stereoloopConfigVersion.cmake"
  # Debian's split OpenCV packages ship no OpenCVConfig.cmake; the package config uses this.
  "${PROJECT_SOURCE_DIR}/cmake/FindOpenCVModules.cmake"
  DESTINATION ${STEREOLOOP_INSTALL_CMAKEDIR} COMPONENT development)

# pkg-config: the public headers need OpenCV's core (opencv4.pc when present; else its flags).
get_target_property(_sl_cv_includes OpenCV::core INTERFACE_INCLUDE_DIRECTORIES)
set(STEREOLOOP_PC_OPENCV_CFLAGS "")
foreach(_dir IN LISTS _sl_cv_includes)
  string(APPEND STEREOLOOP_PC_OPENCV_CFLAGS " -I${_dir}")
endforeach()
string(STRIP "${STEREOLOOP_PC_OPENCV_CFLAGS}" STEREOLOOP_PC_OPENCV_CFLAGS)
set(STEREOLOOP_PC_OPENCV_LIBS "-lopencv_core")
configure_file("${PROJECT_SOURCE_DIR}/cmake/stereoloop.pc.in" "${PROJECT_BINARY_DIR}/stereoloop.pc"
  @ONLY)
install(FILES "${PROJECT_BINARY_DIR}/stereoloop.pc"
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig COMPONENT development)
