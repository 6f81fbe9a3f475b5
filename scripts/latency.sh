#!/usr/bin/env bash
# Regenerates the tables of docs/latency.md (written to docs/latency.tables.md,
# which docs/latency.md quotes from): sensing and actuation delays with and
# without the latency compensation, for every trailer-aware controller on the
# shipped scenarios and both model plants, a stated latency that is wrong,
# and delays with sensor noise (about ten minutes; the NMPC runs take most).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v python3 >/dev/null || { echo "needs python3 (to read the sweeps' aggregate.json)"; exit 1; }
scripts/build.sh --target latency >/dev/null
scripts/build.sh --target hitchpilot_cli >/dev/null
tmp=$(mktemp)
out=$(mktemp -d)
trap 'rm -rf "$tmp" "$out"' EXIT
{
  echo "# Latency compensation: the tables"
  echo
  echo "Made by \`scripts/latency.sh\` on $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), $(date -u +%Y-%m-%d)"
  echo "(tools/latency.cpp): the shipped scenarios with their own settings, the plant and the measurement"
  echo "delays (\`measurement.delay\`, \`measurement.actuation_delay\`) set as named, every controller with its"
  echo "defaults but \`controller.latency_compensation\`. Read with docs/latency.md."
  echo
  build/latency scenarios
  echo
  echo "### The dynamic-noise sweep with its delay compensated"
  echo
  echo "Each row one spec of sweeps/latency/: the ranges of sweeps/dynamic-noise.json (2 cm / 0.5 deg noise and a"
  echo "0.1 s measurement delay on the dynamic plant), seed as given, lombard2026 with its defaults and with"
  echo "\`\"latency_compensation\": 0.1\`. Success: reached the end, no jackknife, end within 0.05 m."
  echo
  echo "| spec | success | jackknifes | runs with a correction | runs with a retry | lateral rms p50 / p90 / p99 (mm) | mean run time (s) |"
  echo "|---|---|---|---|---|---|---|"
  for spec in sweeps/latency/*.json; do
    name=$(basename "$spec" .json)
    build/hitchpilot sweep "$spec" --out "$out/$name" -q
    python3 scripts/sweep_row.py "$spec" "$out/$name" latency
  done
} > "$tmp"
mv "$tmp" docs/latency.tables.md
echo "wrote docs/latency.tables.md"
