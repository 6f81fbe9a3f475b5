find_package(GTest REQUIRED)
include(GoogleTest)

# Everything the CTest suite runs (every test executable and the CLI), so a
# tree that only runs the suite (scripts/sanitize.sh) can build just that.
add_custom_target(hitchpilot_tests)
add_dependencies(hitchpilot_tests hitchpilot_cli)

# hitchpilot_test(NAME SOURCES... [TIMEOUT SECONDS]): TIMEOUT bounds each of
# its tests, for those whose point is bounded time (without it CTest's default applies).
function(hitchpilot_test name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "TIMEOUT" "")
  add_executable(${name} ${arg_UNPARSED_ARGUMENTS})
  add_dependencies(hitchpilot_tests ${name})
  target_link_libraries(${name} PRIVATE hitchpilot hitchpilot_io GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    HITCHPILOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    HITCHPILOT_CLI="$<TARGET_FILE:hitchpilot_cli>")
  if(arg_TIMEOUT)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${arg_TIMEOUT})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

# Core: physics, geometry, controller (maintained with the core library)
hitchpilot_test(test_vehicle test_vehicle.cpp)
hitchpilot_test(test_path test_path.cpp)
hitchpilot_test(test_controller test_controller.cpp)
hitchpilot_test(test_scenarios test_scenarios.cpp)
hitchpilot_test(test_metrics test_metrics.cpp)
hitchpilot_test(test_baselines test_baselines.cpp)
hitchpilot_test(test_articulation_plan test_articulation_plan.cpp)

# I/O and CLI (maintained with src/io and apps/cli)
hitchpilot_test(test_scenario_io test_scenario_io.cpp)
# src/io's file_set.hpp: replacing a set of files, with a rename that fails on cue.
target_include_directories(test_scenario_io PRIVATE ${PROJECT_SOURCE_DIR}/src/io)
hitchpilot_test(test_cli test_cli.cpp)
add_dependencies(test_cli hitchpilot_cli)
# src/io's interrupt_cleanup.hpp: the held sections the writers rename in.
target_include_directories(test_cli PRIVATE ${PROJECT_SOURCE_DIR}/src/io)
# Hostile input: tests/hostile/, generated giant files, path feasibility,
# hostile measurements for every controller (maintained with the hardening work)
# Refusals take milliseconds, the largest inputs under the sanitizers a few
# seconds: 120 s per test leaves room for a busy machine, not for a quadratic pass.
hitchpilot_test(test_hostile_input test_hostile_input.cpp TIMEOUT 120)
add_dependencies(test_hostile_input hitchpilot_cli)

# NMPC (maintained with the NMPC work)
hitchpilot_test(test_nmpc test_nmpc.cpp)

# Packaging: install, then find_package(hitchpilot) from a separate project
add_test(NAME Install.FindPackageConsumerBuildsAndRuns
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(Install.FindPackageConsumerBuildsAndRuns PROPERTIES TIMEOUT 300)

# Reports (maintained with the report work)
hitchpilot_test(test_report test_report.cpp)
add_dependencies(test_report hitchpilot_cli)
# progress.hpp is the CLI's, header-only.
target_include_directories(test_report PRIVATE ${PROJECT_SOURCE_DIR}/apps/cli)
# The report in headless Chromium (Debian's, through playwright-core from
# web/node_modules): it plays the replay, checks the plots against the run's
# files and saves build/artifacts/report.png. Without Chromium it fails.
find_program(HITCHPILOT_NODE node)
add_test(NAME BrowserReport
  COMMAND ${HITCHPILOT_NODE} ${PROJECT_SOURCE_DIR}/tests/browser/report_browser.mjs
          --cli $<TARGET_FILE:hitchpilot_cli>
          --scenario ${PROJECT_SOURCE_DIR}/scenarios/docking.json
          --screenshot ${CMAKE_BINARY_DIR}/artifacts/report.png)
set_tests_properties(BrowserReport PROPERTIES TIMEOUT 120 LABELS browser)

# Plants (maintained with the plants work)
hitchpilot_test(test_plants test_plants.cpp)

# Sweeps and disturbances (maintained with the sweep work, docs/sweep.md)
hitchpilot_test(test_sweep test_sweep.cpp)
hitchpilot_test(test_cli_sweep test_cli_sweep.cpp)
add_dependencies(test_cli_sweep hitchpilot_cli)
