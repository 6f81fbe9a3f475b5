#!/usr/bin/env bash
# The main job: builds hitchpilot and runs the reverse-docking demo, writing
# out/docking/{trace.csv,summary.json,scenario.json,report.html}; ends by
# printing where the report is (one HTML file: open it in any browser).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh --target hitchpilot_cli
out=${1:-out/docking}
rm -rf "$out"
build/hitchpilot run scenarios/docking.json --out "$out" --report "$out/report.html"
echo "docking report: $out/report.html"
