#!/usr/bin/env bash
# Prints the horizon sweep tables (docs/controller.md, "Horizon: the sweep and
# the default"); docs/horizon-sweep.tables.md is
#   scripts/horizon_sweep.sh > docs/horizon-sweep.tables.md
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh --target horizon_sweep >/dev/null
{
  echo "Made by \`scripts/horizon_sweep.sh > docs/horizon-sweep.tables.md\`."
  echo "Machine: $(nproc) cores, $(grep -m1 "model name" /proc/cpuinfo | cut -d: -f2 | sed "s/^ *//"), $(date -u +%Y-%m-%d)"
  echo
  echo "### Paper's averaging (mean of the horizon's steering), the default moving forward"
  echo
  build/horizon_sweep mean
  echo
  echo '### Terminal-articulation averaging (`"averaging": "terminal-articulation"`; the default moving backward)'
  echo
  build/horizon_sweep terminal
}
