#!/usr/bin/env bash
# Instructions per beacon (decode + timing + sync update), per AP solve and per
# beacon through the WifiChain, counted by callgrind on wifi_cost_probe. The
# probe only instruments its three measured parts (--instr-atstart=no) and
# dumps each separately; this script reads the "totals:" (Ir) of each dump.
#   bench/callgrind_wifi.sh [BUILD_DIR] [N_BEACONS] [M_SOLVES] [K_CHAIN_BEACONS]
# Instruction counts do not depend on the machine's load (wall times do).
set -euo pipefail
build=${1:-build/default}
n=${2:-2000}
m=${3:-50}
k=${4:-2000}
probe="${build}/bench/wifi_cost_probe"
[ -x "${probe}" ] || { echo "no ${probe} (cmake --build ${build} --target wifi_cost_probe)" >&2; exit 1; }

work=$(mktemp -d)
trap 'rm -rf "${work}"' EXIT
valgrind --tool=callgrind --instr-atstart=no --callgrind-out-file="${work}/cg.out" \
    "${probe}" "${n}" "${m}" "${k}" > "${work}/probe.txt" 2> "${work}/valgrind.log"
cat "${work}/probe.txt"
# One file per dump: cg.out.1 (beacons), .2 (solves), .3 (chain), plus the final dump.
ir_of() {
    local f
    f=$(grep -l "^desc: Trigger: Client Request: $1" "${work}"/cg.out* | head -n1)
    sed -n 's/^totals: *\([0-9]*\).*/\1/p' "${f}"
}
beacons_ir=$(ir_of beacons)
solves_ir=$(ir_of solves)
chain_ir=$(ir_of chain)
chain_beacons=$(awk '/^chain beacons/{print $3}' "${work}/probe.txt")
awk -v b="${beacons_ir}" -v n="${n}" -v s="${solves_ir}" -v m="${m}" -v c="${chain_ir}" -v k="${chain_beacons}" 'BEGIN{
    printf "decode + timing + sync: %s instructions for %d beacons = %.0f per beacon\n", b, n, b/n
    printf "solve_ap (8 x 16):      %s instructions for %d solves = %.0f per solve\n", s, m, s/m
    if (k > 0) printf "WifiChain::on_beacon:   %s instructions for %d beacons = %.0f per beacon (decode, 1 Hz fixes included)\n", c, k, c/k
}'
