#!/usr/bin/env bash
# Checks systemd/seamposd.service: `systemd-analyze verify` must pass and the
# offline security exposure must stay at or below a threshold.
# usage: check_unit.sh <systemd dir> <work dir> <max exposure>
set -euo pipefail
src_dir=$1
work=$2
max=$3

rm -rf "$work"
mkdir -p "$work"
# verify needs ExecStart's binary to exist: check a copy whose ExecStart points
# at /bin/true, keeping every other line of the unit as installed.
sed -e 's|^ExecStart=/usr/sbin/seamposd|ExecStart=/bin/true|' \
    "$src_dir/seamposd.service" > "$work/seamposd.service"
grep -q '^ExecStart=/bin/true' "$work/seamposd.service" || {
    echo "check_unit: ExecStart=/usr/sbin/seamposd not found in the unit" >&2; exit 1; }

# The unit's User= and groups need not exist on the build machine; verify
# reports nothing for them, but it does for syntax, unknown keys and paths.
out=$(systemd-analyze verify --man=no "$work/seamposd.service" 2>&1) || {
    echo "$out" >&2; echo "check_unit: systemd-analyze verify failed" >&2; exit 1; }
# verify also exits 0 on some warnings (unknown keys, bad values): treat any output about our unit as failure.
if echo "$out" | grep -q "seamposd"; then
    echo "$out" >&2; echo "check_unit: systemd-analyze verify warned about the unit" >&2; exit 1
fi
echo "systemd-analyze verify: ok"

report=$(systemd-analyze security --offline=true --no-pager "$work/seamposd.service" 2>&1) || true
echo "$report"
exposure=$(echo "$report" | sed -n 's/.*Overall exposure level for seamposd.service: \([0-9.]*\).*/\1/p')
if [ -z "$exposure" ]; then
    echo "check_unit: no exposure figure in systemd-analyze security output" >&2; exit 1
fi
echo "exposure: $exposure (threshold $max)"
awk -v e="$exposure" -v m="$max" 'BEGIN { exit !(e <= m) }' || {
    echo "check_unit: exposure $exposure is above $max" >&2; exit 1; }
