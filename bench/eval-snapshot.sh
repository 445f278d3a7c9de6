#!/usr/bin/env bash
# Simulates every bundled scenario at the given seeds and writes seampos eval's
# JSON for each, with the wall-clock fields removed, so two builds can be
# compared figure by figure (bench/eval-compare.py). A refactoring that
# claims unchanged behaviour shows it with:
#   bench/eval-snapshot.sh OLD_BUILD before/ && bench/eval-snapshot.sh NEW_BUILD after/
#   bench/eval-compare.py before/ after/
# sils-20-piconets (160 phones, 600 s) is shortened to SEAMPOS_SNAPSHOT_LONG_S
# seconds (default 60) so a snapshot takes minutes, not an hour.
# SEAMPOS_SNAPSHOT_SCENARIOS="a b" limits it to those bundled scenarios;
# SEAMPOS_SNAPSHOT_EVAL_ARGS="--config F" passes options to every seampos eval.
#   bench/eval-snapshot.sh BUILD_DIR OUT_DIR [SEED...]   (default seeds: 1 2)
set -euo pipefail
build=$1
out=$2
shift 2
seeds=("$@")
[ ${#seeds[@]} -gt 0 ] || seeds=(1 2)
seampos="${build}/tools/seampos"
source_dir=$(cd "$(dirname "$0")/.." && pwd)
long_s=${SEAMPOS_SNAPSHOT_LONG_S:-60}
mkdir -p "${out}"
work=$(mktemp -d)
trap 'rm -rf "${work}"' EXIT
if [ -n "${SEAMPOS_SNAPSHOT_SCENARIOS:-}" ]; then
    read -r -a scenarios <<< "${SEAMPOS_SNAPSHOT_SCENARIOS}"
else
    mapfile -t scenarios < <("${seampos}" sim --list | awk 'NF {print $1}')
fi
for name in "${scenarios[@]}"; do
    scenario="${name}"
    if [ "${name}" = sils-20-piconets ]; then
        scenario="${work}/${name}.toml"
        sed "s/^duration_s = .*/duration_s = ${long_s}/" "${source_dir}/scenarios/${name}.toml" > "${scenario}"
    fi
    for seed in "${seeds[@]}"; do
        rec="${work}/${name}-${seed}"
        "${seampos}" sim --scenario "${scenario}" --seed "${seed}" --out "${rec}" > /dev/null
        # shellcheck disable=SC2086 # the options are words
        "${seampos}" eval --json ${SEAMPOS_SNAPSHOT_EVAL_ARGS:-} "${rec}" 2> "${work}/eval.err" |
            /usr/bin/python3 -c 'import json, sys
d = json.load(sys.stdin)
for k in ("wall_s", "device_seconds_per_s"):
    d.get("run", {}).pop(k, None)
json.dump(d, sys.stdout, indent=1, sort_keys=True)' > "${out}/${name}-${seed}.json"
        rm -rf "${rec}"
        echo "${name} seed ${seed}"
    done
done
