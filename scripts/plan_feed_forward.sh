#!/usr/bin/env bash
# Regenerates docs/plan-feed-forward.md: the docking scenario with the plan's
# steering fed forward (articulation_plan_feed_forward) and with a lower
# measurement filter gain, against the default and the NMPC, clean and under
# sensor noise and delays (about four minutes).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh --target plan_feed_forward >/dev/null
tmp=$(mktemp)
trap 'rm -f "$tmp"' EXIT
{
  echo "# Docking clean and under noise: the plan's steering fed forward, the filter gain, the NMPC"
  echo
  echo "Made by \`scripts/plan_feed_forward.sh\` on $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), $(date -u +%Y-%m-%d):"
  echo "scenarios/docking.json (duration 300 s for the speed rows), controllers with their defaults; the"
  echo "feed-forward column sets \`\"controller\": {\"articulation_plan_feed_forward\": true}\` (docs/controller.md,"
  echo "\"Steering along the plan\"), the filter columns \`\"measurement_filter_gain\": 0.05\` (docs/controller.md,"
  echo "\"Measurement filter\"; the NMPC steers from the same filter). Noise: the standard deviations of position,"
  echo "tractor heading and articulation."
  echo
  build/plan_feed_forward scenarios
} > "$tmp"
mv "$tmp" docs/plan-feed-forward.md
echo "wrote docs/plan-feed-forward.md"
