#!/usr/bin/env bash
# Runs the libFuzzer targets for a bounded time; fails on the first crash,
# leak, sanitizer report, timeout or out-of-memory. They are built with clang
# (address and undefined-behaviour sanitizers, coverage on every object) in the
# sanitizer suite's tree, build-san/ (scripts/sanitize.sh): after that script
# has run, nothing is compiled here.
#   FUZZ_SECONDS   time per target (default 60)
# Seeds: scenarios/*.json, tests/hostile/* and fuzz/regressions/*.json (inputs
# the fuzzer once failed on, kept once mended); the corpus grows in
# build-san/corpus/TARGET (kept between runs). A failing input is kept as
# build-san/artifacts/TARGET/crash-* (or leak-*, timeout-*, oom-*): reproduce
# with build-san/fuzz/TARGET FILE.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${FUZZ_SECONDS:-60}
build=build-san
targets=(fuzz_scenario)
scripts/sanitize.sh --build "${targets[@]}"

export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
status=0
for target in "${targets[@]}"; do
  corpus="$build/corpus/$target" artifacts="$build/artifacts/$target"
  mkdir -p "$corpus" "$artifacts"
  cp -n scenarios/*.json tests/hostile/* fuzz/regressions/*.json "$corpus/" 2>/dev/null || true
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
