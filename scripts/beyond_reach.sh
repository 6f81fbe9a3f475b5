#!/usr/bin/env bash
# Regenerates docs/beyond-reach.md: random 90 deg turns at and past the reach
# of random rigs (the paths the committed sweeps never draw), with the plan's
# steering fed forward and without it (about twelve minutes).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh --target beyond_reach --target hitchpilot >/dev/null
tmp=$(mktemp)
work=$(mktemp -d)
trap 'rm -rf "$tmp" "$work"' EXIT

# One listed case rerun with `hitchpilot run`, as drawn or with one change
# (a Python expression on the scenario file's dict `s`): one table row. The
# run's summary is kept as $work/summary-INDEX-KEEP.json when KEEP is given.
examine() {
  local seed=$1 plant=$2 index=$3 label=$4 change=$5 keep=${6:-}
  build/beyond_reach 150 "$seed" "$plant" --case "$index" >"$work/case.json"
  python3 - "$work/case.json" "$change" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
exec(sys.argv[2])
json.dump(s, open(sys.argv[1], "w"), indent=2)
PY
  build/hitchpilot run "$work/case.json" --out "$work/run" --quiet
  if [ -n "$keep" ]; then cp "$work/run/summary.json" "$work/summary-$index-$keep.json"; fi
  python3 - "$work/run/summary.json" "$index" "$label" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
outcome = "end" if r["reached_end"] else r["end_reason"]
print(f"| {sys.argv[2]} | {sys.argv[3]} | {outcome} | {r['end_distance']:.2f} | {r['end_retries']} | "
      f"{r['corrections']} | {1000 * r['lateral_error']['rms']:.1f} | {r['sim_time']:.1f} |")
PY
}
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
  echo "### Two of those turns examined"
  echo
  echo "Each rerun from its file (\`build/beyond_reach 150 2 dynamic --case I > case.json\`, then"
  echo "\`hitchpilot run case.json\`), as drawn or with one change:"
  echo
  echo "| case | run | outcome | from the end (m) | end retries | corrections | lateral rms (mm) | sim time (s) |"
  echo "|---|---|---|---|---|---|---|---|"
  examine 2 dynamic 39 "as drawn" ""
  examine 2 dynamic 39 "kinematic plant, no noise or delay" "s['plant'] = 'kinematic'; s.pop('measurement')"
  examine 2 dynamic 39 "\`max_desired_articulation\` 0.35" "s['controller'] = {'max_desired_articulation': 0.35}"
  examine 2 dynamic 132 "as drawn" "" drawn
  examine 2 dynamic 132 "60 s longer" "s['duration'] += 60" longer
  echo
  # The case's figures, read from its file and from what `validate` and
  # `params` print for it.
  build/beyond_reach 150 2 dynamic --case 39 >"$work/case39.json"
  build/hitchpilot validate "$work/case39.json" >"$work/validate.txt" 2>&1 || true
  build/hitchpilot params "$work/case39.json" >"$work/params.txt" 2>&1
  python3 - "$work/case39.json" "$work/validate.txt" "$work/params.txt" <<'PY'
import json, math, re, sys
s = json.load(open(sys.argv[1]))
validate, params = open(sys.argv[2]).read(), open(sys.argv[3]).read()
k = s["path"][0]["knots"]  # straight, quarter turn, straight
radius = abs(k[2][1] - k[1][1])
straight = math.hypot(k[3][0] - k[2][0], k[3][1] - k[2][1])
m = re.search(r"curvature ([0-9.]+) 1/m at s = [0-9.]+ m exceeds the ([0-9.]+) 1/m the controller holds", validate)
sharpest, held = float(m.group(1)), float(m.group(2))
limit = float(re.search(r"max_desired_articulation\s+([0-9.]+) rad", params).group(1))
offset_m = float(re.search(r"beyond reach: planned offset rms [0-9.]+ mm, max ([0-9.]+) mm", params).group(1)) / 1000
print(f"Case 39 misses its end for a reason that is not the plant's, the noise's or the delays': its quarter\n"
      f"turn of {radius:.1f} m radius ({sharpest:.3f} 1/m at its sharpest on the spline), followed by {straight:.1f} m of straight, is\n"
      f"beyond what the rig follows at the controller's articulation limit. That limit\n"
      f"(`max_desired_articulation`, {limit:.3f} rad here, from the reverse reserve) holds a trailer radius of\n"
      f"{1 / held:.1f} m ({held:.4f} 1/m), and the final straight is too short to come back from the wider turn.\n"
      f"`hitchpilot validate` warns about that curvature, and `hitchpilot params` shows the plan leaving the\n"
      f"path by up to {offset_m:.2f} m. A higher limit reaches the end, at the cost of the margin reversing keeps against")
PY
  printf 'a jackknife. '
  # Case 132's sentence, from the two runs of it above.
  python3 - "$work/summary-132-drawn.json" "$work/summary-132-longer.json" <<'PY'
import json, sys
drawn, longer = (json.load(open(f)) for f in sys.argv[1:3])
words = {0: "no", 1: "one", 2: "two", 3: "three", 4: "four"}
def count(n, one, many):
    return f"{words.get(n, str(n))} {one if n == 1 else many}"
if drawn["reached_end"]:
    print("Case 132 reaches its end as drawn.")
else:
    cause = "by its duration only" if drawn["end_reason"] == "duration" and longer["reached_end"] else \
        f"({drawn['end_reason']}, and {'' if longer['reached_end'] else 'not '}with 60 s more)"
    where = "crept the last centimetres toward the end" if drawn["end_distance"] < 0.1 else \
        f"was still {drawn['end_distance']:.2f} m from the end"
    print(f"Case 132 misses its end {cause}: {count(drawn['corrections'], 'correction', 'corrections')} and "
          f"{count(drawn['end_retries'], 'end retry', 'end retries')} used up\nthe drawn duration while it {where}.")
PY
  echo
  echo "## The rate share (kinematic plant, a third seed)"
  echo
  build/beyond_reach 300 3 kinematic 0.3 0.4 0.5 0.6 0.75 1.0
} >"$tmp"
mv "$tmp" docs/beyond-reach.md
echo "wrote docs/beyond-reach.md"
