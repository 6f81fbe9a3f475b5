#!/usr/bin/env bash
# Regenerates docs/trailer-types.md: trailer types (3.5 to 13.6 m, 1 to 3
# axles, empty and loaded) on the dynamic plant, default controller, no
# retuning, on the dynamic and the MuJoCo plants (a few minutes).
# One command: scripts/trailer_types.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir="${1:-build}"
if [ ! -d "$build_dir" ]; then
  cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DHITCHPILOT_BUILD_BENCHMARKS=OFF >/dev/null
fi
cmake --build "$build_dir" -j"$(nproc)" --target trailer_types >/dev/null
{
  echo "# Trailer types on the dynamic plant"
  echo
  echo "Made by \`scripts/trailer_types.sh\` on $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//'), $(date -u +%Y-%m-%d); plants \`dynamic\` and \`mujoco\` (docs/plants.md),"
  echo "controller lombard2026 with its defaults, no retuning. Each shipped scenario is run with the trailer's preset"
  echo "(masses, axles, tyres), empty (payload 0) and loaded (the preset's payload). Limits as in issue 4: line"
  echo "steady state <= 0.03 m; circle steady state <= 0.02 m and <= 0.03 rad; end-pose maneuvers final <= 0.05 m and"
  echo "<= 0.01 rad; reached the end without a jackknife."
  echo
  echo "## Dynamic plant"
  echo
  "$build_dir/trailer_types" scenarios dynamic
  echo
  echo "## MuJoCo plant"
  echo
  "$build_dir/trailer_types" scenarios mujoco
} > docs/trailer-types.md
echo "wrote docs/trailer-types.md"
