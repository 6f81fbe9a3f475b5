#!/usr/bin/env bash
# docs/sweep.md's figures on the random path generator ("The random path generator and its curvature bound"):
# the tightest radii it allows and the drafts the kinematic-1000 sweep's
# paths took (tools/random_paths.cpp; a few seconds).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh --target random_paths >/dev/null
echo "Made by \`scripts/random_paths.sh\`, $(date -u +%Y-%m-%d), on $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)."
echo
build/random_paths sweeps/kinematic-1000.json
