#!/usr/bin/env bash
# Builds seampos and runs every test: the default build's full suite (unit,
# gpsd regression, daemon integration with real gpsd clients, pty), the
# whole suite again under ASan+UBSan, and a short run of every fuzz target.
# Installs the Debian packages first, so it works on a fresh Debian 12 machine.
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/install-deps.sh

jobs=$(nproc)
run_preset() {
    local preset=$1; shift
    echo "==> ${preset}: configure, build, test"
    cmake --preset "${preset}" >/dev/null
    cmake --build --preset "${preset}" -j "${jobs}"
    ctest --preset "${preset}" -j "${jobs}" "$@"
}

run_preset asan
run_preset fuzz
# The full suite last, so its summary is the closing line.
run_preset default
