#!/usr/bin/env bash
# Runs the Google Benchmark targets and prints the table with the machine it ran on.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh --target hitchpilot_bench >/dev/null
echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(uname -sr)"
build/bench/hitchpilot_bench --benchmark_repetitions="${REPS:-5}" --benchmark_report_aggregates_only=true "$@"
