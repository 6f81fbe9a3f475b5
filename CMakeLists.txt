cmake_minimum_required(VERSION 3.25)
project(hitchpilot VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HITCHPILOT_BUILD_TESTS "Build the tests" ON)
option(HITCHPILOT_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
option(HITCHPILOT_BUILD_EXAMPLES "Build the examples" ON)
option(HITCHPILOT_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (clang only; scripts/fuzz.sh)" OFF)

include(GNUInstallDirs)

# GCC 12 at -O3 warns of an overlapping memcpy in `"," + std::string(...)`
# (in the writers and the MuJoCo model's XML), a false positive of that
# compiler (GCC bug 105329; Apache Traffic Server silences the same message
# on Debian 12).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
endif()

# --- the controller library: vehicle models, paths, lateral laws, the
# controllers (IPOPT, privately, for the NMPC and the articulation plans) and
# the kinematic plant as a stand-in vehicle. What a vehicle stack embeds:
# no I/O, no simulation, no MuJoCo.
add_library(hitchpilot_control
  src/vehicle/geometry.cpp
  src/vehicle/kinematic_model.cpp
  src/path/quintic_hermite.cpp
  src/path/path.cpp
  src/path/path_progress.cpp
  src/path/feasibility.cpp
  src/lateral/lateral_law.cpp
  src/lateral/anticipation.cpp
  src/control/prediction.cpp
  src/control/tracking_controller.cpp
  src/control/measurement_filter.cpp
  src/control/predictive_trailer_controller.cpp
  src/control/baselines.cpp
  src/plant/kinematic_plant.cpp
)
add_library(hitchpilot::control ALIAS hitchpilot_control)
set_target_properties(hitchpilot_control PROPERTIES EXPORT_NAME control)

# --- the full library: the controller library, the other plants (dynamic,
# MuJoCo, privately), scenarios, metrics, simulation, comparison and sweeps; no I/O
add_library(hitchpilot
  src/scenario/scenario.cpp
  src/metrics/metrics.cpp
  src/sim/simulation.cpp
  src/sim/comparison.cpp
  src/sweep/sampling.cpp
  src/sweep/random_path.cpp
  src/sweep/run.cpp
  src/sweep/aggregate.cpp
)
add_library(hitchpilot::hitchpilot ALIAS hitchpilot)
target_link_libraries(hitchpilot PUBLIC hitchpilot_control)
include(cmake/nmpc.cmake)
include(cmake/plants.cmake)
foreach(lib hitchpilot_control hitchpilot)
  target_include_directories(${lib} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_features(${lib} PUBLIC cxx_std_20)
  target_compile_options(${lib} PRIVATE -Wall -Wextra -Wpedantic)
  set_target_properties(${lib} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endforeach()

# --- I/O: scenario files, trace and summary writers (used by the CLI and tests)
find_package(nlohmann_json 3.10 REQUIRED)
add_library(hitchpilot_io
  src/io/scenario_json.cpp
  src/io/run_output.cpp
  src/io/interrupt_cleanup.cpp
  src/io/file_set.cpp
  src/io/comparison_output.cpp
  src/io/sweep_io.cpp
)
add_library(hitchpilot::io ALIAS hitchpilot_io)
target_include_directories(hitchpilot_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(hitchpilot_io PUBLIC hitchpilot PRIVATE nlohmann_json::nlohmann_json)
target_compile_options(hitchpilot_io PRIVATE -Wall -Wextra -Wpedantic)
set_target_properties(hitchpilot_io PROPERTIES EXPORT_NAME io)

# --- the command-line tool
find_package(CLI11 2.1 REQUIRED)
add_executable(hitchpilot_cli apps/cli/main.cpp apps/cli/cmd_run.cpp apps/cli/cmd_compare.cpp apps/cli/cmd_params.cpp
  apps/cli/cmd_sweep.cpp)
set_target_properties(hitchpilot_cli PROPERTIES OUTPUT_NAME hitchpilot)
target_link_libraries(hitchpilot_cli PRIVATE hitchpilot hitchpilot_io CLI11::CLI11)
target_compile_options(hitchpilot_cli PRIVATE -Wall -Wextra -Wpedantic)
target_compile_definitions(hitchpilot_cli PRIVATE HITCHPILOT_VERSION="${PROJECT_VERSION}")

# --- install and package config, for find_package(hitchpilot)
include(CMakePackageConfigHelpers)
install(TARGETS hitchpilot_control hitchpilot hitchpilot_io EXPORT hitchpilotTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS hitchpilot_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/hitchpilot DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT hitchpilotTargets NAMESPACE hitchpilot::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hitchpilot)
configure_package_config_file(cmake/hitchpilotConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/hitchpilotConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hitchpilot)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/hitchpilotConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/hitchpilotConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/hitchpilotConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hitchpilot)

if(HITCHPILOT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HITCHPILOT_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(HITCHPILOT_BUILD_EXAMPLES)
  add_subdirectory(examples/embed)
endif()
if(HITCHPILOT_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# --- reports: HTML replay and static figures (cmake/report.cmake)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cmake/report.cmake)
  include(cmake/report.cmake)
endif()

# --- tools that regenerate the figures in docs/
add_executable(horizon_sweep tools/horizon_sweep.cpp)
target_link_libraries(horizon_sweep PRIVATE hitchpilot)
add_executable(plan_feed_forward tools/plan_feed_forward.cpp)
target_link_libraries(plan_feed_forward PRIVATE hitchpilot hitchpilot_io)
add_executable(beyond_reach tools/beyond_reach.cpp)
target_link_libraries(beyond_reach PRIVATE hitchpilot hitchpilot_io)
add_executable(latency tools/latency.cpp)
target_link_libraries(latency PRIVATE hitchpilot hitchpilot_io)
add_executable(ablation tools/ablation.cpp)
target_link_libraries(ablation PRIVATE hitchpilot hitchpilot_io)
add_executable(peer_tuning tools/peer_tuning.cpp)
target_link_libraries(peer_tuning PRIVATE hitchpilot hitchpilot_io)
add_executable(plant_gaps tools/plant_gaps.cpp)
target_link_libraries(plant_gaps PRIVATE hitchpilot)
add_executable(random_paths tools/random_paths.cpp)
target_link_libraries(random_paths PRIVATE hitchpilot hitchpilot_io)
add_executable(reset_cost tools/reset_cost.cpp)
target_link_libraries(reset_cost PRIVATE hitchpilot hitchpilot_io)
