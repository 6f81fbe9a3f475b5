#!/usr/bin/env bash
# Regenerates docs/beyond-reach.md: random 90 deg turns at and past the reach
# of random rigs (the paths the committed sweeps never draw), with the plan's
# steering fed forward and without it (about twelve minutes).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh --target beyond_reach >/dev/null
tmp=$(mktemp)
trap 'rm -f "$tmp"' EXIT
{
  echo "# Turns beyond reach: the plan's steering fed forward"
  echo
  echo "Made by \`scripts/beyond_reach.sh\` on $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), $(date -u +%Y-%m-%d)"
  echo "(tools/beyond_reach.cpp). Each case is a scenario file: a rig drawn from the kinematic-1000 sweep's"
  echo "vehicle ranges (L1 2.5-6 m, L2 3-14 m, hitch -1 to +1.2 m, max steer 0.45-0.7 rad, 0.5-0.8 rad/s), a"
  echo "straight of 1.5-3 L2, a quarter circle of radius 0.8-1.5 L2 and a straight of 2-3 L2, reversing"
  echo "(three in four) or forward, 0.5-2 m/s, started on the path; six in ten with sensor noise (up to 2 cm,"
  echo "0.5 deg on heading and articulation) and delays (0, 0.04 or 0.1 s each way). The scenario reader refuses"
  echo "the turns whose curvature the rig cannot hold at all; the rest are beyond reach (planned) or at it."
  echo "The lateral rms is the control point's error from the path, which a turn beyond reach cannot follow:"
  echo "its floor is the plan's own offset. Variants are the defaults with one \`controller\` field changed."
  echo "Percentiles are nearest-rank, as in the sweeps' aggregate.json."
  echo
  echo "## Kinematic plant"
  echo
  build/beyond_reach 300 1 kinematic
  echo
  echo "## Dynamic plant"
  echo
  build/beyond_reach 150 2 dynamic
  echo
  echo "## The rate share (kinematic plant, a third seed)"
  echo
  build/beyond_reach 300 3 kinematic 0.3 0.4 0.5 0.6 0.75 1.0
} >"$tmp"
mv "$tmp" docs/beyond-reach.md
echo "wrote docs/beyond-reach.md"
