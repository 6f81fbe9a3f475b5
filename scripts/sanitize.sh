#!/usr/bin/env bash
# Builds the test suite with AddressSanitizer and UndefinedBehaviorSanitizer
# (clang) into build-san/ and runs it through CTest. Any report fails the test
# that triggered it (UBSan does not recover; ASan aborts).
# The same tree holds the libFuzzer targets (scripts/fuzz.sh): one instrumented
# build of the library serves both.
#   scripts/sanitize.sh [CTEST_ARGS...]   build the suite and run it (e.g. -R ScenarioIo)
#   scripts/sanitize.sh --build TARGET... configure build-san and build only TARGETs (fuzz.sh)
#   SANITIZE_ALL=1                        run the excluded tests too (except the install test)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-deps.sh
build=build-san
jobs=$(nproc)
# -O1: the suite runs several times faster than at -O0 and ASan still sees
# every access; frame pointers give complete stacks in reports. The custom
# build type adds no flags of its own, and no NDEBUG: assertions stay on.
# -fsanitize=fuzzer-no-link: coverage instrumentation for libFuzzer in every
# object (without it the fuzzer would be blind inside the library it fuzzes);
# it links no fuzzer runtime, so the test executables keep gtest's main. Only
# the fuzz targets link libFuzzer (-fsanitize=fuzzer in fuzz/CMakeLists.txt).
flags="-fsanitize=address,undefined -fno-sanitize-recover=all -fsanitize=fuzzer-no-link -fno-omit-frame-pointer -O1 -g"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Sanitize \
  -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_CXX_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DHITCHPILOT_BUILD_TESTS=ON -DHITCHPILOT_BUILD_FUZZERS=ON \
  -DHITCHPILOT_BUILD_BENCHMARKS=OFF -DHITCHPILOT_BUILD_EXAMPLES=OFF >/dev/null
if [ "${1:-}" = --build ]; then
  shift
  cmake --build "$build" -j"$jobs" --target "$@"
  exit 0
fi
# Only what the suite and the fuzzer need: the test executables, the CLI they
# run (hitchpilot_tests) and the fuzz target; not the tools in tools/.
cmake --build "$build" -j"$jobs" --target hitchpilot_tests fuzz_scenario

# detect_leaks: LeakSanitizer runs at exit of every test process.
# MuJoCo and IPOPT are Debian's uninstrumented builds: ASan still checks our
# side of every call; their internals are simply not instrumented.
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# Excluded tests: NAME|reason. The Release suite (scripts/test.sh) runs every one.
excluded=(
  # Cannot run under the sanitizers (not a failure): it builds a separate
  # project with plain flags against the installed static libraries, and
  # objects compiled with -fsanitize cannot link into an uninstrumented executable.
  "Install.FindPackageConsumerBuildsAndRuns|links sanitized libraries into an uninstrumented consumer (undefined __asan_* symbols)"
)
if [ "${SANITIZE_ALL:-0}" = 0 ]; then
  # Cost out of proportion: ~35-50 s each under ASan (4 s in Release), nearly
  # all of it inside the uninstrumented IPOPT solve. Our side of the NMPC
  # (the transcription's callbacks, warm start, fallback) stays covered by
  # NmpcClosedLoop.SolverFailureFallsBackAndKeepsGoing (a closed loop through
  # IPOPT), NmpcDerivatives.MatchFiniteDifferences and NmpcParams.*.
  excluded+=(
    "NmpcClosedLoop.ForwardLineWithOneMetreOffsetConverges|45 s closed loop of IPOPT solves; same code path as the kept NMPC closed loop"
    "NmpcClosedLoop.ReverseLineWithHalfMetreOffsetConvergesWithoutJackknife|45 s closed loop of IPOPT solves; same code path, reversing"
    "NmpcClosedLoop.ConstraintsHoldAlongReverseDocking|50 s closed loop of IPOPT solves; checks constraint values, not memory"
    "NmpcClosedLoop.DeterministicTrace|36 s: two IPOPT closed loops compared bit for bit; determinism is a Release-suite property"
  )
fi
exclude=""
echo "sanitizer suite: excluded tests (all run in the Release suite):"
for entry in "${excluded[@]}"; do
  name=${entry%%|*}
  echo "  - $name: ${entry#*|}"
  exclude+="${exclude:+|}^${name//./\\.}\$"
done
ctest --test-dir "$build" --output-on-failure -j"$jobs" -E "$exclude" --timeout 900 "$@"
