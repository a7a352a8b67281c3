# Built-in plugins, a folder per kind. They meet only through libcore's interfaces and registries.
# NLopt (Debian libnlopt-dev 2.7.1) provides the nlopt:<ALGORITHM> controllers.
find_package(NLopt REQUIRED)
# Ceres (Debian libceres-dev 2.1) fits the ceres-surrogate controller's response surfaces.
find_package(Ceres REQUIRED)

stereoloop_listed_sources(STEREOLOOP_PLUGIN_SOURCES
  builtins_marker.cc
  controllers/bayes.cc
  controllers/ceres_surrogate.cc
  controllers/es_core.cc
  controllers/extremum_seeking.cc
  controllers/frame_search.cc
  controllers/gaussian_process.cc
  controllers/nlopt_controller.cc
  controllers/sweep_controller.cc
  matchers/fast_bm.cc
  matchers/fast_bm_batch.cc
  matchers/fast_bm_cache.cc
  matchers/fast_bm_decide.cc
  matchers/fast_bm_params.cc
  matchers/fast_bm_prefilter.cc
  matchers/fast_bm_search.cc
  matchers/fast_bm_speckle_sums.cc
  matchers/opencv_bm.cc
  matchers/opencv_common.cc
  matchers/opencv_export.cc
  matchers/opencv_sgbm.cc
  metrics/confidence.cc
  metrics/search_confidence.cc
  metrics/density.cc
  metrics/gt_error.cc
  metrics/gt_metrics.cc
  metrics/lr_consistency.cc
  metrics/outlier_fraction.cc
  metrics/p8.cc
  metrics/p8_metrics.cc
  metrics/photometric_census.cc
  metrics/photometric_error.cc
  metrics/uniqueness_margin.cc
  metrics/voxel_count.cc
  scenes/calibration.cc
  scenes/files.cc
  scenes/kitti.cc
  scenes/middeval3.cc
  scenes/middlebury_2006.cc
  scenes/middlebury_v2.cc
  scenes/scene_loading.cc
  scenes/synthetic_render.cc
  scenes/synthetic_scene.cc)

# fast-bm's AVX2 loops (matchers/fast_bm_search_avx2.h): x86-64 only, chosen at run time
# (stereoloop/simd.h); their own translation unit, outside unity batches, as libcore's kernels.
stereoloop_listed_sources(STEREOLOOP_PLUGIN_AVX2_SOURCES matchers/fast_bm_search_avx2.cc)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  list(APPEND STEREOLOOP_PLUGIN_SOURCES ${STEREOLOOP_PLUGIN_AVX2_SOURCES})
  set(STEREOLOOP_PLUGINS_HAVE_AVX2 ON)
endif()
set_source_files_properties(${STEREOLOOP_PLUGIN_AVX2_SOURCES}
  PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

add_library(stereoloop_builtins STATIC ${STEREOLOOP_PLUGIN_SOURCES})
if(STEREOLOOP_PLUGINS_HAVE_AVX2)
  target_compile_definitions(stereoloop_builtins PRIVATE STEREOLOOP_HAVE_AVX2_KERNELS)
endif()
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
