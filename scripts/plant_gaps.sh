#!/usr/bin/env bash
# docs/plants.md's open-loop tables: the dynamic and the MuJoCo plant against
# the kinematic one under the same commands (tools/plant_gaps.cpp; a few
# seconds).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh --target plant_gaps >/dev/null
echo "Made by \`scripts/plant_gaps.sh\`, $(date -u +%Y-%m-%d), on $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs): open loop, the same 20 ms commands to both plants from the origin, the largest gap over the run."
echo
build/plant_gaps
