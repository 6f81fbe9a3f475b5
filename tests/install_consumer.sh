#!/usr/bin/env bash
# Installs the built project into a temporary prefix, then builds and runs
# examples/embed on its own against it with find_package(hitchpilot
# COMPONENTS control), as a vehicle-stack project would, and checks that the
# controller alone brings no simulation dependency (MuJoCo) into its link.
# Then builds a second consumer on the whole package (hitchpilot::hitchpilot
# and hitchpilot::io): it reads a shipped scenario, runs it and steps the
# MuJoCo plant once. Between the two, the package config is configured with
# each kind of component request (required, optional, unknown, io without
# nlohmann_json) and must find or refuse each as documented.
set -euo pipefail
build_dir=$1
source_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build_dir" --prefix "$work/prefix" >/dev/null
# nlohmann_json hidden: the controller alone must not need it.
# Makefiles: the link line is read from their link.txt.
cmake -G "Unix Makefiles" -S "$source_dir/examples/embed" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_DISABLE_FIND_PACKAGE_nlohmann_json=ON >/dev/null
cmake --build "$work/consumer" -j2 >/dev/null
link_line=$(cat "$work/consumer/CMakeFiles/embed_controller.dir/link.txt")
if grep -qi mujoco <<<"$link_line"; then
  echo "hitchpilot::control links MuJoCo: $link_line" >&2
  exit 1
fi
# Read first: inside an `if`, a failing ldd in a pipeline would pass unseen.
deps=$(ldd "$work/consumer/embed_controller")
if grep -qi mujoco <<<"$deps"; then
  echo "embed_controller loads MuJoCo: $deps" >&2
  exit 1
fi
grep -q ipopt <<<"$link_line" || { echo "hitchpilot::control does not link IPOPT: $link_line" >&2; exit 1; }
"$work/consumer/embed_controller" | tail -1 | grep -q "^docked after"

# The package config's components, configured without building: what each
# request finds, with nlohmann_json hidden where io's dependency is the point.
# config_case NAME ok|fail PATTERN "FIND_PACKAGE ARGS" [CMAKE ARGS...]: the
# configure must succeed or fail as said, and its output match PATTERN.
config_case() {
  local name=$1 expect=$2 pattern=$3 args=$4 dir="$work/config-$1" out rc
  shift 4
  mkdir "$dir"
  cat >"$dir/CMakeLists.txt" <<CMAKE
cmake_minimum_required(VERSION 3.25)
project(hitchpilot_config_$name LANGUAGES NONE)
find_package(hitchpilot $args)
message(STATUS "found=\${hitchpilot_FOUND} control=\${hitchpilot_control_FOUND} io=\${hitchpilot_io_FOUND} bogus=\${hitchpilot_bogus_FOUND}")
CMAKE
  rc=0
  out=$(cmake -S "$dir" -B "$dir/build" -DCMAKE_PREFIX_PATH="$work/prefix" "$@" 2>&1) || rc=$?
  if { [ "$expect" = ok ] && [ "$rc" != 0 ]; } || { [ "$expect" = fail ] && [ "$rc" = 0 ]; }; then
    echo "find_package(hitchpilot $args) $*: expected $expect, cmake exited $rc:" >&2
    echo "$out" >&2
    exit 1
  fi
  grep -q -- "$pattern" <<<"$out" || { echo "config case $name: no \"$pattern\" in:" >&2; echo "$out" >&2; exit 1; }
}
no_json=-DCMAKE_DISABLE_FIND_PACKAGE_nlohmann_json=ON
config_case all ok "found=1 control=TRUE io=TRUE" "REQUIRED"
config_case all-without-json fail "nlohmann_json" "REQUIRED" $no_json
config_case optional-io ok "found=1 control=TRUE io=FALSE" "REQUIRED COMPONENTS control OPTIONAL_COMPONENTS io" $no_json
config_case required-io fail "nlohmann_json" "REQUIRED COMPONENTS control io" $no_json
config_case bogus fail "unknown component(s) bogus" "REQUIRED COMPONENTS control bogus"
config_case optional-bogus ok "found=1 control=TRUE io= bogus=FALSE" "REQUIRED COMPONENTS control OPTIONAL_COMPONENTS bogus"

mkdir "$work/full"
cat >"$work/full/CMakeLists.txt" <<'CMAKE'
cmake_minimum_required(VERSION 3.25)
project(hitchpilot_full_consumer LANGUAGES CXX)
find_package(hitchpilot REQUIRED)
add_executable(full_consumer main.cpp)
target_link_libraries(full_consumer PRIVATE hitchpilot::hitchpilot hitchpilot::io)
target_compile_features(full_consumer PRIVATE cxx_std_20)
CMAKE
cat >"$work/full/main.cpp" <<'CPP'
#include <cmath>
#include <cstdio>
#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/sim/simulation.hpp"
int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const hitchpilot::Scenario sc = hitchpilot::io::load_scenario_file(argv[1]);
  const hitchpilot::RunResult r = hitchpilot::run_scenario(sc);
  auto mujoco = hitchpilot::make_plant(sc, "mujoco");
  mujoco->reset({}, 0.0, 0.0);
  mujoco->advance({0.0, 1.0}, 0.02);
  const bool moved = std::isfinite(mujoco->state().x_m) && mujoco->state().x_m > 0.0;
  std::printf("%s reached_end=%d mujoco_moved=%d\n", sc.name.c_str(), r.summary.reached_end ? 1 : 0, moved ? 1 : 0);
  return r.summary.reached_end && moved ? 0 : 1;
}
CPP
cmake -S "$work/full" -B "$work/full/build" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$work/full/build" -j2 >/dev/null
"$work/full/build/full_consumer" "$source_dir/scenarios/line-backward.json" | grep -q "reached_end=1 mujoco_moved=1"
echo "installed package found: the example built on hitchpilot::control alone (no MuJoCo) and docked;"
echo "a consumer of hitchpilot::hitchpilot and hitchpilot::io read, ran and stepped MuJoCo;"
echo "the package config found or refused each component request as documented"
