# libFuzzer targets (scripts/fuzz.sh). Built in the sanitizer suite's clang
# tree, build-san/ (scripts/sanitize.sh, -DHITCHPILOT_BUILD_FUZZERS=ON), which
# compiles every object with address and undefined-behaviour sanitizers and
# -fsanitize=fuzzer-no-link, so the library is instrumented for coverage too;
# only the fuzzer executables link libFuzzer's main (-fsanitize=fuzzer).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "HITCHPILOT_BUILD_FUZZERS needs clang (libFuzzer); configure with CMAKE_CXX_COMPILER=clang++")
endif()

add_executable(fuzz_scenario fuzz_scenario.cpp)
target_link_libraries(fuzz_scenario PRIVATE hitchpilot hitchpilot_io)
target_compile_options(fuzz_scenario PRIVATE -Wall -Wextra)
target_link_options(fuzz_scenario PRIVATE -fsanitize=fuzzer)
