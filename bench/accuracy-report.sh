#!/usr/bin/env bash
# Regenerates docs/results/accuracy.md end to end: simulates every scenario of
# the plan below at the held-out seeds, evaluates each recording with the
# engines configured as deployed (the shipped config/seampos.toml, or a
# deployment file of config/deploy/ where the deployment is said to know its
# APs' clocks), and the matched-model study (--oracle-config) apart, then
# writes the tables (bench/accuracy-report.py). Seeds 1-16 are for tuning;
# no figure of this report comes from them.
#   bench/accuracy-report.sh BUILD_DIR [--seeds "1001 1002"] [--max-duration S]
#                            [--jobs N] [--out FILE] [--keep DIR]
# Defaults: seeds 1001-1032, full durations, 2 jobs, out docs/results/accuracy.md.
# --max-duration caps every scenario's duration_s (CI's smoke run; such a
# report says so in its header and is no result).
set -euo pipefail
build=$1
shift
source_dir=$(cd "$(dirname "$0")/.." && pwd)
seeds=$(seq -s ' ' 1001 1032)
max_duration=""
jobs=2
out="${source_dir}/docs/results/accuracy.md"
keep=""
while [ $# -gt 0 ]; do
    case "$1" in
        --seeds) seeds=$2; shift 2 ;;
        --max-duration) max_duration=$2; shift 2 ;;
        --jobs) jobs=$2; shift 2 ;;
        --out) out=$2; shift 2 ;;
        --keep) keep=$2; shift 2 ;;
        *) echo "accuracy-report.sh: unknown option $1" >&2; exit 2 ;;
    esac
done
seampos="$(cd "${build}" && pwd)/tools/seampos"
[ -x "${seampos}" ] || { echo "accuracy-report.sh: no ${seampos}" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "${work}"' EXIT
mkdir -p "${work}/json" "${work}/scenarios"

# The plan: scenario and the configurations it is evaluated with. "shipped" is
# config/seampos.toml; "deploy:NAME" is config/deploy/NAME.toml; "oracle" the
# matched-model study.
plan() {
    local cell
    for cell in single-gnss single-network four-gnss four-network; do
        echo "table4-1-${cell} shipped"
        local time=${cell#*-}
        local deploy=aps-gnss-disciplined
        [ "${time}" = network ] && deploy=aps-network-time
        local variant
        for variant in synced resynced; do
            echo "table4-1-${cell}-${variant} shipped deploy:${deploy} oracle"
        done
    done
    echo "sec3-5-2-dwc-gnss shipped"
    echo "sec3-5-2-static-network shipped"
    echo "realistic-single-ftm shipped"
    echo "realistic-four-ftm shipped"
    echo "realistic-sec3-5-2-ftm shipped"
    echo "held-utc-aps-indoors shipped deploy:aps-gnss-disciplined oracle"
}

# One job: "scenario config seed" -> json/scenario.config.seed.json
run_one() {
    local name=$1 config=$2 seed=$3
    local scenario="${source_dir}/scenarios/${name}.toml"
    if [ -n "${max_duration}" ]; then
        scenario="${work}/scenarios/${name}.toml"
    fi
    local rec="${work}/rec-${name}-${config//:/-}-${seed}"
    local args=()
    case "${config}" in
        shipped) ;;
        oracle) args=(--oracle-config) ;;
        deploy:*) args=(--config "${source_dir}/config/deploy/${config#deploy:}.toml") ;;
    esac
    "${seampos}" sim --scenario "${scenario}" --seed "${seed}" --out "${rec}" > /dev/null
    "${seampos}" eval --json "${args[@]}" "${rec}" > "${work}/json/${name}.${config//:/-}.${seed}.json"
    rm -rf "${rec}"
}
export -f run_one
export seampos source_dir work max_duration

if [ -n "${max_duration}" ]; then
    while read -r name _; do
        # A capped copy that keeps the scenario's base chain resolvable.
        sed "s/^duration_s = .*/duration_s = ${max_duration}/" "${source_dir}/scenarios/${name}.toml" \
            > "${work}/scenarios/${name}.toml"
        grep -q '^duration_s' "${work}/scenarios/${name}.toml" ||
            sed -i "1i duration_s = ${max_duration}" "${work}/scenarios/${name}.toml"
    done < <(plan)
    for f in "${source_dir}"/scenarios/*.toml; do
        [ -e "${work}/scenarios/$(basename "$f")" ] || cp "$f" "${work}/scenarios/"
    done
fi

plan | while read -r name configs; do
    for config in ${configs}; do
        for seed in ${seeds}; do echo "${name} ${config} ${seed}"; done
    done
done | xargs -P "${jobs}" -L 1 bash -c 'run_one "$0" "$1" "$2"'

[ -z "${keep}" ] || { mkdir -p "${keep}"; cp "${work}"/json/*.json "${keep}/"; }
command=("bench/accuracy-report.sh" "BUILD_DIR")
[ -z "${max_duration}" ] || command+=(--max-duration "${max_duration}")
/usr/bin/python3 "${source_dir}/bench/accuracy-report.py" "${work}/json" --seeds "${seeds}" \
    --max-duration "${max_duration}" --command "${command[*]} --seeds \"${seeds}\"" > "${out}"
echo "accuracy-report.sh: wrote ${out}"
