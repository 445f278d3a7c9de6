#!/usr/bin/env bash
# Simulates every bundled scenario (or the ones named), then evaluates each
# recording, and prints per scenario: recording size, simulation and evaluation
# speed in device-seconds per second, and peak RSS. Reports; asserts nothing.
#   bench/measure_scenarios.sh [BUILD_DIR] [SCENARIO...]
set -euo pipefail
build=${1:-build/default}
shift || true
seampos="${build}/tools/seampos"
if [ $# -gt 0 ]; then
    scenarios=("$@")
else
    mapfile -t scenarios < <("${seampos}" sim --list | awk 'NF {print $1}')
fi

work=$(mktemp -d)
trap 'rm -rf "${work}"' EXIT
printf '%-26s %10s %12s %10s %12s %10s\n' scenario size_MB sim_dev_s/s sim_RSS_MB eval_dev_s/s eval_RSS_MB
for name in "${scenarios[@]}"; do
    out="${work}/${name}"
    /usr/bin/time -f "%e %M" -o "${work}/sim.time" "${seampos}" sim --scenario "${name}" --out "${out}" \
        > "${work}/sim.log"
    sim_speed=$(sed -n 's/.*(\([0-9.]*\) device-seconds per second).*/\1/p' "${work}/sim.log")
    read -r _ sim_rss < "${work}/sim.time"
    /usr/bin/time -f "%e %M" -o "${work}/eval.time" "${seampos}" eval "${out}" --json > "${work}/eval.json"
    eval_speed=$(/usr/bin/python3 -c 'import json,sys; print("%.0f" % json.load(open(sys.argv[1]))["run"]["device_seconds_per_s"])' \
        "${work}/eval.json")
    read -r _ eval_rss < "${work}/eval.time"
    size=$(du -sb "${out}" | awk '{printf "%.2f", $1 / 1e6}')
    printf '%-26s %10s %12s %10.1f %12s %10.1f\n' "${name}" "${size}" "${sim_speed:-?}" \
        "$(awk -v k="${sim_rss}" 'BEGIN {print k / 1024}')" "${eval_speed}" "$(awk -v k="${eval_rss}" 'BEGIN {print k / 1024}')"
    rm -rf "${out}"
done
