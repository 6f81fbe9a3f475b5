find_package(benchmark REQUIRED)
add_executable(hitchpilot_bench bench_controller.cpp)
target_link_libraries(hitchpilot_bench PRIVATE hitchpilot benchmark::benchmark)
