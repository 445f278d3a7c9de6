#!/usr/bin/env bash
# The daemon's CPU and memory with the WiFi chain under ~100 beacons/s (issue #5):
# simulates scenarios/bench-100-beacons.toml (10 APs x 98 TU, one device with
# GNSS + wifi, 120 s), replays it through seamposd at recorded pace (--rate 1)
# with a `seampos watch` client and an AP map in a temporary SQLite file, and
# samples utime+stime (/proc/PID/stat) and VmRSS/VmHWM (/proc/PID/status)
# once a second. Reports; asserts nothing.
#   bench/measure_wifi_daemon.sh [BUILD_DIR] [SCENARIO] [--rate R]
# SEAMPOS_CLI overrides the `seampos` binary used for sim and watch (default BUILD_DIR/tools/seampos).
set -euo pipefail
build=${1:-build/default}
here=$(cd "$(dirname "$0")/.." && pwd)
scenario=${2:-${here}/scenarios/bench-100-beacons.toml}
rate=1
cli=${SEAMPOS_CLI:-${build}/tools/seampos}
if [ "${3:-}" = "--rate" ]; then rate=$4; fi

work=$(mktemp -d)
daemon=""
cleanup() {
    if [ -n "${daemon}" ] && kill -0 "${daemon}" 2>/dev/null; then kill "${daemon}"; fi
    rm -rf "${work}"
}
trap cleanup EXIT
rec="${work}/rec"
socket="${work}/s.sock"
"${cli}" sim --scenario "${scenario}" --out "${rec}" > "${work}/sim.log"
pcap=$(find "${rec}" -name wifi.pcap | head -n1)
beacons=$(capinfos -M -c -T "${pcap}" | awk -F'\t' 'NR==2{print $2}')
span_s=$(capinfos -M -u -T "${pcap}" | awk -F'\t' 'NR==2{printf "%.1f", $2}')

"${build}/daemon/seamposd" --foreground --log-level warn --socket "${socket}" \
    --ap-map "${work}/apmap.sqlite" --replay "${rec}" --rate "${rate}" --wait-client \
    > "${work}/daemon.log" 2>&1 &
daemon=$!
for _ in $(seq 200); do [ -S "${socket}" ] && break; sleep 0.05; done
"${cli}" watch --socket "${socket}" --json > "${work}/watch.json" 2>/dev/null &
watcher=$!

tck=$(getconf CLK_TCK)
# One line per second: wall_s cpu_ticks rss_kb hwm_kb (fields 14, 15 of stat:
# utime, stime; the comm field has no spaces for seamposd).
t0=$(date +%s.%N)
while kill -0 "${daemon}" 2>/dev/null; do
    stat=$(cat "/proc/${daemon}/stat" 2>/dev/null) || break
    status=$(cat "/proc/${daemon}/status" 2>/dev/null) || break
    now=$(date +%s.%N)
    ticks=$(awk '{print $14 + $15}' <<< "${stat}")
    rss=$(awk '/^VmRSS/{print $2}' <<< "${status}")
    hwm=$(awk '/^VmHWM/{print $2}' <<< "${status}")
    echo "$(awk -v a="${t0}" -v b="${now}" 'BEGIN{printf "%.3f", b-a}') ${ticks} ${rss} ${hwm}" >> "${work}/samples"
    sleep 1
done
wait "${daemon}" || echo "seamposd exited with $?" >&2
daemon=""
wait "${watcher}" || true

tpv=$(grep -c '"class":"TPV"' "${work}/watch.json" || true)
wifi_tpv=$(grep '"class":"TPV"' "${work}/watch.json" | grep -c '"source":"wifi"' || true)
echo "scenario $(basename "${scenario}"): ${beacons} beacons in ${span_s} s of wifi.pcap" \
     "($(awk -v b="${beacons}" -v s="${span_s}" 'BEGIN{printf "%.1f", (s>0)? b/s : 0}') beacons/s), replay rate ${rate}"
echo "client: ${tpv} TPV (${wifi_tpv} with source wifi)"
# Whole run, and the steady part (samples from 10 s on, when the engine has fixes and APs).
awk -v tck="${tck}" '
    {t[NR]=$1; c[NR]=$2; if ($4>hwm) hwm=$4; if ($3>rss) rss=$3}
    END {
        n=NR; if (n < 2) {print "too few samples"; exit}
        printf "samples %d over %.1f s: CPU %.2f s = %.2f %% of one core; peak VmRSS %d KiB, VmHWM %d KiB\n",
               n, t[n]-t[1], (c[n]-c[1])/tck, 100*(c[n]-c[1])/tck/(t[n]-t[1]), rss, hwm
        for (i=1; i<=n && t[i]-t[1] < 10; i++) ;
        if (i < n) printf "from 10 s on (%.1f s): %.2f %% of one core\n", t[n]-t[i], 100*(c[n]-c[i])/tck/(t[n]-t[i])
    }' "${work}/samples"
if [ -s "${work}/daemon.log" ]; then echo "daemon log (warnings):"; tail -n 5 "${work}/daemon.log"; fi
