#!/usr/bin/env bash
# Installs the built project into a temporary prefix, then builds and runs
# examples/embed on its own against it with find_package(hitchpilot), as a
# vehicle-stack project would.
set -euo pipefail
build_dir=$1
source_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build_dir" --prefix "$work/prefix" >/dev/null
cmake -S "$source_dir/examples/embed" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$work/consumer" -j2 >/dev/null
"$work/consumer/embed_controller" | tail -1 | grep -q "^docked after"
echo "installed package found, example built and docked"
