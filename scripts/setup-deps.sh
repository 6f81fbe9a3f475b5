#!/usr/bin/env bash
# Installs the Debian packages hitchpilot builds with. Idempotent; needs root
# (or sudo) the first time on a fresh machine.
set -euo pipefail
# core build and tests
packages=(cmake g++ make nlohmann-json3-dev libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev)
# the NMPC baseline
packages+=(coinor-libipopt-dev pkg-config)
# the MuJoCo plant
packages+=(libmujoco-dev)
# reports and figures (added by the report work)
packages+=(chromium gnuplot-nox fonts-dejavu-core)
# fuzzing (scripts/fuzz.sh): clang, its libFuzzer and sanitizer runtimes
# (libclang_rt.fuzzer-x86_64.a is in libclang-rt-14-dev), llvm-symbolizer for reports
packages+=(clang libclang-rt-14-dev llvm)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then exit 0; fi
echo "installing: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
