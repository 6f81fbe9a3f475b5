#!/usr/bin/env bash
# Builds everything and runs every test through CTest (Release, build/), then
# the suite under AddressSanitizer and UndefinedBehaviorSanitizer
# (scripts/sanitize.sh, clang, build-san/) and the fuzz targets for a bounded
# time (scripts/fuzz.sh, built in that same build-san/ tree).
#   SANITIZE=0      skip the sanitizer suite
#   FUZZ_SECONDS=N  time per fuzz target (default 60; 0 skips fuzzing)
# Prints the time each step took.
set -euo pipefail
cd "$(dirname "$0")/.."
times=()
step() {  # step NAME COMMAND...: runs it and records its wall time
  local name=$1 start=$SECONDS
  shift
  "$@"
  times+=("$(printf '%-16s %4d s' "$name" $((SECONDS - start)))")
}
step "release build" scripts/build.sh
step "release tests" ctest --test-dir build --output-on-failure -j"$(nproc)"
if [ "${SANITIZE:-1}" != 0 ]; then
  step "sanitizer build" scripts/sanitize.sh --build hitchpilot_tests fuzz_scenario
  step "sanitizer tests" scripts/sanitize.sh
fi
if [ "${FUZZ_SECONDS:-60}" != 0 ]; then step "fuzz" scripts/fuzz.sh; fi
echo "step times (load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)):"
printf '  %s\n' "${times[@]}" "$(printf '%-16s %4d s' total "$SECONDS")"
