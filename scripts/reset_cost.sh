#!/usr/bin/env bash
# docs/controller.md's figures on what building and resetting lombard2026
# cost ("What building and resetting cost"): the join plans reset() makes on
# the kinematic-1000 sweep's starts, as drawn and moved farther off
# (tools/reset_cost.cpp; about 3 minutes). Timings are wall clock: run it
# alone on the machine.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh --target reset_cost >/dev/null
echo "Made by \`scripts/reset_cost.sh\`, $(date -u +%Y-%m-%d), on $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)."
echo
build/reset_cost sweeps/kinematic-1000.json "${MOVED_SAMPLES:-100}" scenarios/*.json
