#!/usr/bin/env bash
# Regenerates the pictures in docs/images/ from the shipped scenarios:
#   docs/images/docking-report.png            screenshot of the docking report
#                                             (headless Chromium, via the browser test)
#   docs/images/{line-backward,circle-backward,docking}-{lateral-error,heading-error,path}.{svg,png}
#                                             the paper-style figures (`hitchpilot plot`, gnuplot)
# Usage: scripts/make_figures.sh [OUT_DIR]   (default docs/images)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-docs/images}
scripts/build.sh --target hitchpilot_cli >/dev/null
mkdir -p "$out"
runs=$(mktemp -d)
trap 'rm -rf "$runs"' EXIT
for name in line-backward circle-backward docking; do
  build/hitchpilot run "scenarios/$name.json" --out "$runs/$name" --quiet
  build/hitchpilot plot "$runs/$name" --out "$out" --prefix "$name-"
done
# The browser test plays the report, checks it and leaves the screenshot;
# it shows a fixed moment (55 % of the run), so the picture is repeatable.
node tests/browser/report_browser.mjs --cli build/hitchpilot --scenario scenarios/docking.json \
  --screenshot "$out/docking-report.png" >/dev/null
echo "wrote $out/docking-report.png"
