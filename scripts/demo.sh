#!/usr/bin/env bash
# The main job: installs what is needed, builds, starts seamposd on the bundled
# demo recording and shows, through `seampos watch`, the fixes a client receives.
# SEAMPOS_DEMO_RATE sets the replay speed (default 4x real time; 1 = recorded pace).
set -euo pipefail
cd "$(dirname "$0")/.."

scripts/install-deps.sh
cmake --preset default >/dev/null
cmake --build --preset default --target seamposd seampos demo_recording

bin=build/default
run_dir=$(mktemp -d /tmp/seampos-demo.XXXXXX)
socket="${run_dir}/seampos.sock"
trap 'kill "${daemon_pid}" 2>/dev/null || true; rm -rf "${run_dir}"' EXIT

"${bin}/daemon/seamposd" --foreground --socket "${socket}" \
    --replay "${bin}/demo-recording" --rate "${SEAMPOS_DEMO_RATE:-4}" --wait-client &
daemon_pid=$!
for _ in $(seq 100); do [ -S "${socket}" ] && break; sleep 0.1; done

# watch prints one line per fix; it ends when the replay is over and seamposd exits.
"${bin}/tools/seampos" watch --socket "${socket}"
wait "${daemon_pid}"
