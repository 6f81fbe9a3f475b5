#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (address and undefined-behaviour
# sanitizers) into build-fuzz/ and runs each for a bounded time; fails on the
# first crash, leak, sanitizer report, timeout or out-of-memory.
#   FUZZ_SECONDS   time per target (default 60)
# Seeds: scenarios/*.json and tests/hostile/*; the corpus grows in
# build-fuzz/corpus/TARGET (kept between runs). A failing input is kept as
# build-fuzz/artifacts/TARGET/crash-* (or leak-*, timeout-*, oom-*): reproduce
# with build-fuzz/fuzz/TARGET FILE.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-deps.sh
seconds=${FUZZ_SECONDS:-60}
build=build-fuzz
flags="-fsanitize=address,undefined -fno-sanitize-recover=all -fsanitize=fuzzer-no-link -fno-omit-frame-pointer -g -O1"
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DHITCHPILOT_BUILD_FUZZERS=ON -DHITCHPILOT_BUILD_TESTS=OFF \
  -DHITCHPILOT_BUILD_BENCHMARKS=OFF -DHITCHPILOT_BUILD_EXAMPLES=OFF >/dev/null
cmake --build "$build" -j"$(nproc)" --target fuzz_scenario

export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
status=0
for target in fuzz_scenario; do
  corpus="$build/corpus/$target" artifacts="$build/artifacts/$target"
  mkdir -p "$corpus" "$artifacts"
  cp -n scenarios/*.json tests/hostile/* "$corpus/" 2>/dev/null || true
  echo "fuzzing $target for ${seconds} s"
  # -timeout: one input taking over 10 s is a finding (parsing is bounded);
  # -rss_limit_mb: so is one needing over 2 GB.
  if ! "$build/fuzz/$target" "$corpus" -dict=fuzz/scenario.dict -max_total_time="$seconds" \
      -max_len=65536 -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$artifacts/" 2>"$build/$target.log"; then
    tail -n 60 "$build/$target.log" >&2
    echo "$target: FAILED; the input is in $artifacts/" >&2
    status=1
  else
    grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$build/$target.log" || true
    echo "$target: no finding"
  fi
done
exit $status
