# libcore: the stereoloop core library (types, registry, loop parts). It knows no concrete plugin.
stereoloop_listed_sources(STEREOLOOP_CORE_SOURCES
  src/actuator_space.cc
  src/adaptive_matcher.cc
  src/atomic_write.cc
  src/camera.cc
  src/confidence_features.cc
  src/confidence_model.cc
  src/confidence_pass_baseline.cc
  src/config.cc
  src/controller.cc
  src/controller_options.cc
  src/decision_batch.cc
  src/disparity.cc
  src/disparity_io.cc
  src/evaluation.cc
  src/horopter.cc
  src/image_io.cc
  src/loop.cc
  src/matcher_plant.cc
  src/matcher.cc
  src/metric.cc
  src/metric_selection.cc
  src/objective.cc
  src/observation.cc
  src/parameter.cc
  src/pfm.cc
  src/plant.cc
  src/plugin_module.cc
  src/preset.cc
  src/registry.cc
  src/scene.cc
  src/sequence.cc
  src/simd.cc
  src/stereo_pair.cc
  src/summary.cc
  src/summary_builder.cc
  src/text.cc
  src/text_io.cc)

# Kernels built once per instruction set (src/confidence_pass.h): the AVX2 one on x86-64 only,
# chosen at run time (stereoloop/simd.h). Each is its own translation unit, outside unity
# batches: the AVX2 file compiles only its own code for AVX2 (target pragmas), and sharing a
# translation unit would put other code in that region.
stereoloop_listed_sources(STEREOLOOP_CORE_AVX2_SOURCES src/confidence_pass_avx2.cc)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  list(APPEND STEREOLOOP_CORE_SOURCES ${STEREOLOOP_CORE_AVX2_SOURCES})
  set(STEREOLOOP_HAVE_AVX2_KERNELS ON)
endif()
set_source_files_properties(src/confidence_pass_baseline.cc src/confidence_pass_avx2.cc
  PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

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
if(STEREOLOOP_HAVE_AVX2_KERNELS)
  target_compile_definitions(stereoloop_core PRIVATE STEREOLOOP_HAVE_AVX2_KERNELS)
endif()

# The learned confidence models (models/*.yml): found in the source tree when it exists (a build
# tree), else in the installation's share/stereoloop/models (ConfidenceModelFolder()).
set_property(SOURCE src/confidence_model.cc APPEND PROPERTY COMPILE_DEFINITIONS
  "STEREOLOOP_SOURCE_MODELS_DIR=\"${PROJECT_SOURCE_DIR}/models\"")
