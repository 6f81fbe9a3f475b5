find_package(GTest REQUIRED)
include(GoogleTest)

function(hitchpilot_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE hitchpilot hitchpilot_io GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    HITCHPILOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    HITCHPILOT_CLI="$<TARGET_FILE:hitchpilot_cli>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

# Core: physics, geometry, controller (maintained with the core library)
hitchpilot_test(test_vehicle test_vehicle.cpp)
hitchpilot_test(test_path test_path.cpp)
hitchpilot_test(test_controller test_controller.cpp)
hitchpilot_test(test_scenarios test_scenarios.cpp)

# I/O and CLI (maintained with src/io and apps/cli)
hitchpilot_test(test_scenario_io test_scenario_io.cpp)
hitchpilot_test(test_cli test_cli.cpp)
add_dependencies(test_cli hitchpilot_cli)
