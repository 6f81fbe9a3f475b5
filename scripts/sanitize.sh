#!/usr/bin/env bash
# Builds the test suite with AddressSanitizer and UndefinedBehaviorSanitizer
# into build-asan/ and runs it through CTest. Any report fails the test that
# triggered it (UBSan does not recover; ASan aborts).
# Extra arguments go to ctest (e.g. -R ScenarioIo).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-deps.sh
build=build-asan
# -O1: the suite runs several times faster than at -O0 and ASan still sees
# every access; frame pointers give complete stacks in reports. The custom
# build type adds no flags of its own, and no NDEBUG: assertions stay on.
flags="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -O1 -g"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Sanitize \
  -DCMAKE_CXX_FLAGS="$flags" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DHITCHPILOT_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" -j"$(nproc)"

# detect_leaks: LeakSanitizer runs at exit of every test process.
# MuJoCo and IPOPT are Debian's uninstrumented builds: ASan still checks our
# side of every call; their internals are simply not instrumented.
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# Excluded, each because it cannot run under the sanitizers, not because it fails:
#  - Install.FindPackageConsumerBuildsAndRuns builds a separate project, with
#    plain flags, against the installed static libraries; objects compiled with
#    -fsanitize cannot link into an uninstrumented executable (undefined
#    __asan_* symbols). The Release suite (scripts/test.sh) runs it.
exclude='^Install\.FindPackageConsumerBuildsAndRuns$'
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" -E "$exclude" --timeout 900 "$@"
