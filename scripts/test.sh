#!/usr/bin/env bash
# Builds everything and runs every test through CTest, then the same suite
# under AddressSanitizer and UndefinedBehaviorSanitizer (scripts/sanitize.sh)
# and the fuzz targets for a bounded time (scripts/fuzz.sh).
#   SANITIZE=0      skip the sanitizer suite
#   FUZZ_SECONDS=N  time per fuzz target (default 60; 0 skips fuzzing)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
ctest --test-dir build --output-on-failure -j"$(nproc)"
if [ "${SANITIZE:-1}" != 0 ]; then scripts/sanitize.sh; fi
if [ "${FUZZ_SECONDS:-60}" != 0 ]; then scripts/fuzz.sh; fi
