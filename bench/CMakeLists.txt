add_executable(bench_kernel bench_kernel.cpp)
target_link_libraries(bench_kernel PRIVATE dfmrac_lib benchmark::benchmark)
target_compile_definitions(bench_kernel PRIVATE DFMRAC_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
