#!/usr/bin/env bash
# The hitch transient's measurement (docs/controller.md, "The hitch offset's
# transient"): the S-bends of examples/hitch-transient/, forward and
# reversing, and the docking scenario, with the defaults and with
# `"hitch_transient": false`, each with one approach (`"end_retries": 0`) and
# no plan from the start; prints the lateral rms in mm (kinematic plant).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh --target hitchpilot_cli >/dev/null
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "Made by \`scripts/hitch_transient.sh\`, $(date -u +%Y-%m-%d), on $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); lateral rms (mm), corrections; kinematic plant, one approach (end_retries 0), no plan from the start."
echo
echo "| scenario | hitch offset (m) | hitch transient (the default) | \`hitch_transient: false\` |"
echo "|---|---|---|---|"
for f in examples/hitch-transient/s-bend-forward.json examples/hitch-transient/s-bend-backward.json scenarios/docking.json; do
  name=$(basename "$f" .json)
  row="| $name | $(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["vehicle"]["hitch_offset"])' "$f")"
  for transient in true false; do
    python3 - "$f" "$transient" "$tmp/$name-$transient.json" <<'PY'
import json, sys
sc = json.load(open(sys.argv[1]))
c = sc.get("controller", {"name": "lombard2026"})
if isinstance(c, str):
    c = {"name": c}
c["hitch_transient"] = sys.argv[2] == "true"
c["end_retries"] = 0  # one approach: the rms is the tracking's alone
# No plan from the start either: with the transient on, its profile's first
# articulation differs from the start's, and the join's plan would be
# measured in place of the transient.
c["articulation_plan_from_start"] = False
sc["controller"] = c
json.dump(sc, open(sys.argv[3], "w"))
PY
    build/hitchpilot run "$tmp/$name-$transient.json" --out "$tmp/$name-$transient" -q
    row="$row | $(python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); print("%.1f, %d%s" % (1000*s["lateral_error"]["rms"], s["corrections"], "" if s["reached_end"] else ", no end"))' "$tmp/$name-$transient/summary.json")"
  done
  echo "$row |"
done
