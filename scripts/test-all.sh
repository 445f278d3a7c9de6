#!/usr/bin/env bash
# Builds seampos and runs every test: the default build's full suite (unit,
# gpsd regression, daemon integration with real gpsd clients, pty), the
# whole suite again under ASan+UBSan, and a short run of every fuzz target.
# Installs the Debian packages first, so it works on a fresh Debian 12 machine.
# Every stage's wall time goes to build/ci-stage-times.txt (docs/ci.md), so a
# slow CI run shows where its time went.
set -euo pipefail
cd "$(dirname "$0")/.."

times_file=build/ci-stage-times.txt
mkdir -p build
: > "${times_file}"
stage() {
    local name=$1; shift
    local start=$SECONDS
    "$@"
    printf '%-16s %5d s\n' "${name}" $((SECONDS - start)) >> "${times_file}"
}

stage deps scripts/install-deps.sh

jobs=$(nproc)
run_preset() {
    local preset=$1; shift
    echo "==> ${preset}: configure, build, test"
    stage "${preset}-configure" cmake --preset "${preset}" >/dev/null
    stage "${preset}-build" cmake --build --preset "${preset}" -j "${jobs}"
    stage "${preset}-test" ctest --preset "${preset}" -j "${jobs}" "$@"
}

# The ci-* presets are asan/fuzz/default plus the build-time switches of
# cmake/SeamposBuildSpeed.cmake (unity batches, lld; docs/ci.md), in their own
# build/ci-* folders, so developers' build/<preset> trees are left as they are.
run_preset ci-asan
run_preset ci-fuzz
echo "==> stage times so far (all of them end up in ${times_file})"
cat "${times_file}"
# The full suite, then the accuracy report's smoke run.
run_preset ci-default
# The accuracy report's script on two held-out seeds, scenarios cut to 90 s,
# so bench/accuracy-report.sh cannot rot (docs/results/accuracy.md is its full run).
echo "==> accuracy report, smoke run"
stage accuracy-smoke bench/accuracy-report.sh build/ci-default --seeds "1001 1002" --max-duration 90 \
    --jobs "${jobs}" --out build/accuracy-smoke.md
grep -q '^| table4-1-four-gnss ' build/accuracy-smoke.md
printf '%-16s %5d s\n' total "${SECONDS}" >> "${times_file}"
