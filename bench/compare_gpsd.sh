#!/usr/bin/env bash
# The same NMEA log through seamposd (imported, replayed --fast) and through
# gpsd (gpsfake -1): fixes out, wall time, CPU time and peak RSS of each daemon.
#   bench/compare_gpsd.sh [BUILD_DIR] LOG
# gpsd's figures are sampled from /proc while gpsfake runs it (gpsfake kills it
# at the end, so a wrapper cannot report them); the last sample is printed.
set -euo pipefail
build=${1:-build/default}
log=$2
work=$(mktemp -d)
trap 'rm -rf "${work}"' EXIT

"${build}/tools/seampos" import-nmea "${log}" "${work}/rec" >/dev/null
echo "seamposd: $(bench/measure_daemon.sh "${build}" "${work}/rec" | tail -n 2 | tr '\n' ' ')"

sample_gpsd() {
    local pid="" hwm="" ticks=""
    while kill -0 "$1" 2>/dev/null; do
        [ -n "${pid}" ] || pid=$(pgrep -n -x gpsd || true)
        if [ -n "${pid}" ] && [ -r "/proc/${pid}/status" ]; then
            hwm=$(awk '/VmHWM/ {print $2}' "/proc/${pid}/status" 2>/dev/null || echo "${hwm}")
            ticks=$(awk '{print $14 + $15}' "/proc/${pid}/stat" 2>/dev/null || echo "${ticks}")
        fi
        sleep 0.01
    done
    echo "${hwm:-?} ${ticks:-?}"
}
start=$(date +%s.%N)
gpsfake -1 -p -q "${log}" > "${work}/gpsd.out" 2>/dev/null &
fake=$!
read -r hwm ticks < <(sample_gpsd "${fake}")
wait "${fake}" || true
end=$(date +%s.%N)
tpv=$(grep -c '"class":"TPV"' "${work}/gpsd.out" || true)
hz=$(getconf CLK_TCK)
awk -v s="${start}" -v e="${end}" -v t="${ticks}" -v hz="${hz}" -v m="${hwm}" -v n="${tpv}" \
    'BEGIN{printf "gpsd (gpsfake -1): %d TPV, wall %.2f s (gpsfake paces the feed), CPU %.2f s, peak RSS %s KiB\n", n, e-s, t/hz, m}'
