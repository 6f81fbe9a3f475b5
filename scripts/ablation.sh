#!/usr/bin/env bash
# Regenerates docs/ablation.md: the shipped scenarios with the defaults and
# with one design choice changed at a time.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh --target ablation >/dev/null
{
  echo "# What each choice is worth"
  echo
  echo "Made by \`scripts/ablation.sh\` on $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), $(date -u +%Y-%m-%d); kinematic plant, controller lombard2026."
  echo
  build/ablation scenarios/*.json
} > docs/ablation.md
echo "wrote docs/ablation.md"
