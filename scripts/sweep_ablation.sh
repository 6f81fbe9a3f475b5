#!/usr/bin/env bash
# Regenerates docs/sweep-ablation.md: the kinematic-1000 and dynamic-noise
# sweeps for lombard2026 with the end-of-run and robustness choices switched
# off one at a time, on the committed seed and on a second one that played no
# part in choosing them. Each variant is a spec in sweeps/ablation/ (the
# committed spec's ranges, one controller, a "controller" override).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v python3 >/dev/null || { echo "needs python3 (to read aggregate.json)"; exit 1; }
scripts/build.sh --target hitchpilot_cli >/dev/null
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
{
  echo "# Robustness choices, swept"
  echo
  echo "Made by \`scripts/sweep_ablation.sh\` on $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), $(date -u +%Y-%m-%d). Controller lombard2026; each row one spec of sweeps/ablation/ (the ranges of sweeps/kinematic-1000.json or sweeps/dynamic-noise.json, seed as given, one \`controller\` override). Success: reached the end, no jackknife, end within 0.05 m. Seeds 20260601 and 20260602 are the committed sweeps' (kinematic, dynamic); 777 played no part in choosing the defaults."
  echo
  echo "| spec | seed | override | success | jackknifes | runs with a correction | runs with a retry | lateral rms p50 / p90 (mm) | mean run time (s) |"
  echo "|---|---|---|---|---|---|---|---|---|"
  for spec in sweeps/ablation/*.json; do
    name=$(basename "$spec" .json)
    build/hitchpilot sweep "$spec" --out "$out/$name" -q
    python3 scripts/sweep_row.py "$spec" "$out/$name" ablation
  done
} > docs/sweep-ablation.md
echo "wrote docs/sweep-ablation.md"
