add_executable(bench_kernel bench_kernel.cpp)
dfmrac_warnings(bench_kernel)
target_link_libraries(bench_kernel PRIVATE dfmrac_internals benchmark::benchmark)
target_compile_definitions(bench_kernel PRIVATE DFMRAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_study bench_study.cpp)
dfmrac_warnings(bench_study)
target_link_libraries(bench_study PRIVATE dfmrac_internals benchmark::benchmark)
target_compile_definitions(bench_study PRIVATE DFMRAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_step_cost bench_step_cost.cpp)
dfmrac_warnings(bench_step_cost)
target_link_libraries(bench_step_cost PRIVATE dfmrac_internals benchmark::benchmark)

add_executable(point_costs point_costs.cpp)
dfmrac_warnings(point_costs)
target_link_libraries(point_costs PRIVATE dfmrac_internals)

add_executable(bench_lanes bench_lanes.cpp)
dfmrac_warnings(bench_lanes)
target_link_libraries(bench_lanes PRIVATE dfmrac_internals benchmark::benchmark)
target_compile_definitions(bench_lanes PRIVATE DFMRAC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
