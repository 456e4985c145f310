add_executable(bench_kernel bench_kernel.cpp)
target_link_libraries(bench_kernel PRIVATE dfmrac_internals benchmark::benchmark)
target_compile_definitions(bench_kernel PRIVATE DFMRAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_study bench_study.cpp)
target_link_libraries(bench_study PRIVATE dfmrac_internals benchmark::benchmark)
target_compile_definitions(bench_study PRIVATE DFMRAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_step_cost bench_step_cost.cpp)
target_link_libraries(bench_step_cost PRIVATE dfmrac_internals benchmark::benchmark)

add_executable(point_costs point_costs.cpp)
target_link_libraries(point_costs PRIVATE dfmrac_internals)
