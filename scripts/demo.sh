#!/usr/bin/env bash
# The main job: builds hitchpilot and runs the reverse-docking demo, writing
# out/docking/{trace.csv,summary.json,report.md}.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh --target hitchpilot_cli
out=${1:-out/docking}
rm -rf "$out"
build/hitchpilot run scenarios/docking.json --out "$out"
