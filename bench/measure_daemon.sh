#!/usr/bin/env bash
# Replay speed, CPU time and peak RSS of seamposd on a recording, with a real
# client (seampos watch) reading every fix. Reports; asserts nothing.
#   bench/measure_daemon.sh [BUILD_DIR] [RECORDING] [--rate R]
# Without --rate the replay runs as fast as the daemon and client allow.
set -euo pipefail
build=${1:-build/default}
recording=${2:-${build}/demo-recording}
pace=(--fast)
if [ "${3:-}" = "--rate" ]; then pace=(--rate "$4"); fi

work=$(mktemp -d)
trap 'rm -rf "${work}"' EXIT
socket="${work}/s.sock"

/usr/bin/time -f "%e %U %S %M" -o "${work}/time" \
    "${build}/daemon/seamposd" --foreground --log-level warn --socket "${socket}" \
    --replay "${recording}" "${pace[@]}" --wait-client &
daemon=$!
for _ in $(seq 200); do [ -S "${socket}" ] && break; sleep 0.05; done
"${build}/tools/seampos" watch --socket "${socket}" --json > "${work}/tpv.json"
wait "${daemon}"

read -r wall user sys rss_kb < "${work}/time"
fixes=$(grep -c '"class":"TPV"' "${work}/tpv.json" || true)
# Recorded span: first and last receive time of the recording's NMEA lines.
span_s=$(awk 'NR==1{a=$1} {b=$1} END{printf "%.3f", (b-a)/1e9}' "${recording}"/*/gnss.nmea)
speed=$(awk -v s="${span_s}" -v w="${wall}" 'BEGIN{printf "%.1f", (w>0)? s/w : 0}')
echo "recording ${recording}: ${span_s} s recorded, ${fixes} TPV received by the client"
echo "wall ${wall} s (${speed}x real time), CPU user ${user} s + sys ${sys} s, peak RSS ${rss_kb} KiB"
