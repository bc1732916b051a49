# Micro-benchmarks (Google Benchmark): the contact law and a whole DEM step.
# The peer comparison lives in column_collapse/ (shell drivers, `make bench`).
find_package(benchmark REQUIRED)
add_executable(talus_micro_bench micro/dem_bench.cpp)
target_link_libraries(talus_micro_bench PRIVATE talus benchmark::benchmark)
target_compile_options(talus_micro_bench PRIVATE ${TALUS_WARNINGS})
target_compile_definitions(talus_micro_bench PRIVATE TALUS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
