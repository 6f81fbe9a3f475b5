#!/usr/bin/env bash
# Regenerates docs/comparison.md: every shipped scenario with every controller
# on the kinematic plant (or the plant given as $PLANT).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh --target hitchpilot_cli >/dev/null
out=${OUT:-out/compare}
controllers=${CONTROLLERS:-$(build/hitchpilot list | awk '/^controllers:/{f=1;next} /^plants:/{f=0} f{print $1}' | paste -sd,)}
build/hitchpilot compare scenarios/*.json --controllers "$controllers" ${PLANT:+--plant "$PLANT"} --out "$out" --quiet
{
  echo "# Controllers side by side"
  echo
  echo "Made by \`scripts/compare.sh\` ($(date -u +%Y-%m-%d)): \`hitchpilot compare scenarios/*.json --controllers $controllers\`."
  echo
  cat "$out/comparison.md"
} > docs/comparison.md
echo "wrote docs/comparison.md"
