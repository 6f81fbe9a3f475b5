#!/usr/bin/env bash
# Regenerates docs/peer-tuning.md: the trailer cascades' gains swept on the
# committed random sweep (where their defaults are chosen), checked on three
# sweeps that chose nothing (the same draws over other ranges, another seed,
# the dynamic plant) and on the shipped scenarios (about fifteen minutes).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh --target peer_tuning >/dev/null
tmp=$(mktemp)
trap 'rm -f "$tmp"' EXIT
{
  echo "# The trailer cascades' gains"
  echo
  echo "Made by \`scripts/peer_tuning.sh\` on $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), $(date -u +%Y-%m-%d)."
  echo
  build/peer_tuning sweeps/kinematic-1000.json \
    sweeps/kinematic-stress.json sweeps/ablation/kinematic-777-defaults.json sweeps/dynamic-noise.json \
    -- scenarios/*.json
} > "$tmp"
mv "$tmp" docs/peer-tuning.md
echo "wrote docs/peer-tuning.md"
