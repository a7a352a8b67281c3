# libexperiments: the engine the faces share (target stereoloop::experiments, libstereoloop-
# experiments.so). Everything a run does besides the loop itself, which is libcore's: resolving
# scenes and matcher parameters from a request, the files of a match, a sweep or a tune, journals
# and resume, and the experiment engine of `compare` (experiment files, the job matrix, the
# runner, baselines, oracles, typed job records and reports). The CLI (apps/stereoloop) and the
# Python module only parse, print and call it. Not to be confused with experiments/ at the top of
# the repository, which holds the studies' definitions and scripts.
#
# It knows no concrete plugin: scenes, matchers, metrics and controllers come from libcore's
# registries (the CLI links the built-ins, the Python module loads them as a module).
set(STEREOLOOP_EXPERIMENTS_SOURCES
  src/compare_run.cc
  src/confidence_train.cc
  src/csv.cc
  src/evaluation_journal.cc
  src/experiment_baselines.cc
  src/experiment_file.cc
  src/experiment_matrix.cc
  src/experiment_runner.cc
  src/hash.cc
  src/job_record.cc
  src/json_output.cc
  src/match_output.cc
  src/matcher_options.cc
  src/output_lock.cc
  src/parameter_config.cc
  src/plant_journal.cc
  src/plot.cc
  src/progress.cc
  src/report.cc
  src/report_markdown.cc
  src/report_model.cc
  src/report_plots.cc
  src/report_summary.cc
  src/ros2_yaml.cc
  src/run_fingerprint.cc
  src/run_setup.cc
  src/scene_options.cc
  src/stop_request.cc
  src/sweep_files.cc
  src/sweep_results.cc
  src/sweep_run.cc
  src/track_run.cc
  src/tune_run.cc
  src/warm_start.cc)
list(TRANSFORM STEREOLOOP_EXPERIMENTS_SOURCES PREPEND "${CMAKE_CURRENT_SOURCE_DIR}/")

add_library(stereoloop_experiments SHARED ${STEREOLOOP_EXPERIMENTS_SOURCES})
add_library(stereoloop::experiments ALIAS stereoloop_experiments)
set_target_properties(stereoloop_experiments PROPERTIES
  OUTPUT_NAME stereoloop-experiments
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR})
target_include_directories(stereoloop_experiments
  PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>
  PRIVATE
    ${CMAKE_CURRENT_SOURCE_DIR}/src)
# Public headers expose nlohmann::ordered_json (job records, result files) and libcore's types.
target_link_libraries(stereoloop_experiments
  PUBLIC stereoloop::core nlohmann_json::nlohmann_json
  PRIVATE OpenCV::imgproc OpenCV::imgcodecs OpenCV::ml yaml-cpp TBB::tbb)
# confidence_train.cc records the version in the models it writes.
set_source_files_properties(src/confidence_train.cc PROPERTIES COMPILE_DEFINITIONS
  "STEREOLOOP_VERSION=\"${PROJECT_VERSION}\"")

# The plot runner (plot.h) runs the scripts of plots/: the source tree's from a build tree,
# <libdir>/<relative path> from an installed libstereoloop.so (PlotsFolder() in plot.h).
file(RELATIVE_PATH _sl_plots_from_libdir "${CMAKE_INSTALL_FULL_LIBDIR}"
     "${CMAKE_INSTALL_PREFIX}/${STEREOLOOP_INSTALL_PLOTDIR}")
set_source_files_properties(src/plot.cc PROPERTIES COMPILE_DEFINITIONS
  "STEREOLOOP_SOURCE_PLOTS_DIR=\"${PROJECT_SOURCE_DIR}/plots\";STEREOLOOP_BUILD_LIBRARY_DIR=\"$<TARGET_FILE_DIR:stereoloop_core>\";STEREOLOOP_INSTALLED_PLOTS_DIR=\"${_sl_plots_from_libdir}\"")
