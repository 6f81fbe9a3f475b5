#!/usr/bin/env bash
# Regenerates docs/plan-feed-forward.md: the docking scenario with the
# defaults, with the plan's steering at the full rate, without the
# feed-forward and with the earlier filter gain, against the NMPC, clean and
# under sensor noise and delays, then the plan's share of the steering rate
# over the same cases (about three minutes).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh --target plan_feed_forward >/dev/null
tmp=$(mktemp)
trap 'rm -f "$tmp"' EXIT
{
  echo "# Docking clean and under noise: the plan's steering fed forward, its rate share, the filter gain, the NMPC"
  echo
  echo "Made by \`scripts/plan_feed_forward.sh\` on $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), $(date -u +%Y-%m-%d):"
  echo "scenarios/docking.json (duration 300 s for the speed rows), controllers with their defaults (for"
  echo "lombard2026: the plan's steering fed forward with half the steering rate left to the feedback, and"
  echo "\`measurement_filter_gain\` 0.05; docs/controller.md, \"Steering along the plan\" and \"Measurement filter\")."
  echo "Each other column changes one or two \`controller\` fields: \`\"articulation_plan_rate_share\": 1\`,"
  echo "\`\"articulation_plan_feed_forward\": false\`, and \`\"measurement_filter_gain\": 0.15\` (the defaults"
  echo "before 2026-12-18; the NMPC steers from the same filter). Noise: the standard deviations of position,"
  echo "tractor heading and articulation."
  echo
  build/plan_feed_forward scenarios
} > "$tmp"
mv "$tmp" docs/plan-feed-forward.md
echo "wrote docs/plan-feed-forward.md"
