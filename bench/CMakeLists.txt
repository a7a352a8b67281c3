# Google Benchmark suite (target `bench`): fast-bm against cv::StereoBM on the same images, in one
# run. scripts/bench builds it, runs it with JSON output and writes the ratio table into
# docs/performance.md.
find_package(benchmark REQUIRED)

add_executable(bench fast_bm_bench.cc)
target_include_directories(bench PRIVATE ${PROJECT_SOURCE_DIR}/plugins)
target_link_libraries(bench PRIVATE
  stereoloop::plugins OpenCV::core OpenCV::calib3d TBB::tbb benchmark::benchmark)
target_compile_definitions(bench PRIVATE STEREOLOOP_BENCH_DATA_DIR="${STEREOLOOP_DATA_DIR}")
