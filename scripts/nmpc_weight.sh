#!/usr/bin/env bash
# The NMPC's steering-rate weight against the paper's method (README, "How
# well it works"; docs/nmpc.md, "Weights"): docking and
# short-trailer-lane-change run by `nmpc` with its default weights and with
# the steering-rate weight halved (`"controller": {"nmpc": {"weights":
# {"steer_rate": 0.005}}}`,
# the rest of the file as shipped), and by `lombard2026` as shipped; prints
# the lateral rms in mm (kinematic plant). About a minute.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh --target hitchpilot_cli >/dev/null
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "Made by \`scripts/nmpc_weight.sh\`, $(date -u +%Y-%m-%d), on $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs); lateral rms (mm), kinematic plant."
echo
echo "| scenario | lombard2026 | nmpc, default weights | nmpc, steer_rate weight 0.005 | lombard2026 / nmpc at 0.005 |"
echo "|---|---|---|---|---|"
rms() { python3 -c 'import json,sys; print("%.1f" % (1000 * json.load(open(sys.argv[1]))["lateral_error"]["rms"]))' "$1/summary.json"; }
for f in scenarios/docking.json scenarios/short-trailer-lane-change.json; do
  name=$(basename "$f" .json)
  python3 - "$f" "$tmp/$name-half.json" <<'PY'
import json, sys
sc = json.load(open(sys.argv[1]))
c = sc.get("controller", {"name": "lombard2026"})
if isinstance(c, str):
    c = {"name": c}
c.setdefault("nmpc", {}).setdefault("weights", {})["steer_rate"] = 0.005
sc["controller"] = c
json.dump(sc, open(sys.argv[2], "w"))
PY
  build/hitchpilot run "$f" --controller lombard2026 --out "$tmp/$name-lombard" -q
  build/hitchpilot run "$f" --controller nmpc --out "$tmp/$name-nmpc" -q
  build/hitchpilot run "$tmp/$name-half.json" --controller nmpc --out "$tmp/$name-half" -q
  l=$(rms "$tmp/$name-lombard")
  n=$(rms "$tmp/$name-nmpc")
  h=$(rms "$tmp/$name-half")
  ratio=$(python3 -c "print('%.2f' % ($l / $h))")
  echo "| $name | $l | $n | $h | $ratio |"
done
