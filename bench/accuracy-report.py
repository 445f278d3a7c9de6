#!/usr/bin/python3
"""Writes docs/results/accuracy.md from the eval JSON files bench/accuracy-report.sh
collected (one per scenario, configuration and seed: NAME.CONFIG.SEED.json).

    bench/accuracy-report.py JSON_DIR --seeds "1001 ..." [--max-duration S] [--command TEXT]

Table 4-1's AP figures are the thesis's statistic: mean and std over every AP's
final estimate, pooled over seeds, with the availability (APs with an estimate)
beside; the located-only mean and the within-run std are extra columns. Other
figures are means over seeds with their standard error.
"""
import argparse
import collections
import json
import math
import os
import re
import sys

CONFIG_NAMES = {
    "shipped": "shipped",
    "deploy-aps-gnss-disciplined": "APs on GNSS/PTP",
    "deploy-aps-network-time": "APs on network time",
    "oracle": "oracle (study)",
}


CONFIG_ORDER = ["shipped", "deploy-aps-gnss-disciplined", "deploy-aps-network-time", "oracle"]


def run_order(item):
    (scenario, config), _ = item
    return scenario, CONFIG_ORDER.index(config) if config in CONFIG_ORDER else len(CONFIG_ORDER)


def load(json_dir):
    runs = collections.defaultdict(list)  # (scenario, config) -> [evaluation]
    for name in sorted(os.listdir(json_dir)):
        m = re.fullmatch(r"(.+)\.([^.]+)\.(\d+)\.json", name)
        if not m:
            continue
        with open(os.path.join(json_dir, name)) as f:
            runs[(m.group(1), m.group(2))].append(json.load(f))
    return runs


def mean_se(values):
    values = [v for v in values if v is not None]
    if not values:
        return None, None, 0
    n = len(values)
    mu = sum(values) / n
    if n < 2:
        return mu, None, n
    sd = math.sqrt(sum((v - mu) ** 2 for v in values) / (n - 1))
    return mu, sd / math.sqrt(n), n


def fmt(v, digits=2):
    return "–" if v is None else f"{v:.{digits}f}"


def fmt_se(mu, se, digits=2):
    if mu is None:
        return "–"
    return fmt(mu, digits) if se is None else f"{fmt(mu, digits)} ± {fmt(se, digits)}"


def test_of(label):
    m = re.search(r"(^|[^A-Za-z])test ([1-4])($|[^0-9])", label, re.I)
    return m.group(2) if m else None


def ap_run(evaluation, label):
    n = test_of(label)
    tests = evaluation.get("wifi_tests", {})
    return tests[n] if n and n in tests else evaluation


def pooled_final(evaluations, label):
    """Every (seed, AP) final error of the run the label names, and the availability."""
    errors, aps, solved = [], 0, 0
    for e in evaluations:
        final = ap_run(e, label).get("ap_final", {})
        errors += [x for x in final.get("errors_m", []) if x is not None]
        aps += final.get("aps", 0)
        solved += final.get("solved", 0)
    mu = sum(errors) / len(errors) if errors else None
    sd = (math.sqrt(sum((x - mu) ** 2 for x in errors) / (len(errors) - 1)) if len(errors) > 1 else None)
    return mu, sd, (solved / aps if aps else None), len(errors)


def thesis_rows(evaluations):
    """(label, {metric: thesis value}) in the scenario's order."""
    rows = collections.OrderedDict()
    for r in evaluations[0].get("thesis", []):
        rows.setdefault(r["label"], {})[r["metric"]] = r["thesis"]
    return rows


def row_values(evaluations, label, key):
    out = []
    for e in evaluations:
        for r in e.get("thesis", []):
            if r["label"] == label and key in r:
                out.append(r[key])
                break
    return out


def has_ap_rows(evaluations):
    return any(r["metric"].startswith("ap_") for r in evaluations[0].get("thesis", []))


def table41(runs, out):
    out.append("## AP location error (Table 4-1's statistic)\n")
    out.append("Mean and std (m, horizontal) over every AP's final estimate, pooled over the seeds; "
               "availability: the share of (seed, AP) with an estimate. Located-only: the mean over "
               "(device, AP, second) samples of APs that count as located, averaged over seeds; "
               "within-run std: the std over those samples, averaged over seeds.\n")
    out.append("| scenario | row | engine config | thesis mean | ours mean | thesis std | ours std "
               "| availability | located-only mean | within-run std |")
    out.append("|---|---|---|---|---|---|---|---|---|---|")
    for (scenario, config), evaluations in sorted(runs.items(), key=run_order):
        if not has_ap_rows(evaluations):
            continue
        for label, metrics in thesis_rows(evaluations).items():
            if not any(m.startswith("ap_") for m in metrics):
                continue
            mu, sd, avail, _ = pooled_final(evaluations, label)
            located = mean_se(row_values(evaluations, label, "located_only"))[0]
            within = mean_se(row_values(evaluations, label, "within_run_std_m"))[0]
            out.append(f"| {scenario} | {label} | {CONFIG_NAMES.get(config, config)} "
                       f"| {fmt(metrics.get('ap_error_mean_m'))} | {fmt(mu)} "
                       f"| {fmt(metrics.get('ap_error_std_m'))} | {fmt(sd)} | {fmt(avail)} "
                       f"| {fmt(located)} | {fmt(within)} |")
    out.append("")


def group(e, path):
    node = e
    for part in path:
        node = node.get(part, {}) if isinstance(node, dict) else {}
    return node if isinstance(node, dict) else {}


def positioning(runs, out):
    out.append("## Device positioning\n")
    out.append("WiFi fixes (`by_module.wifi`) and every published fix (`overall`): mean over seeds ± "
               "standard error. The bound ratio is eval's `crlb_ratio` for those fixes (docs/eval.md); "
               "NEES/dof is the estimator's own covariance against truth (consistent: 1).\n")
    out.append("| scenario | engine config | thesis (row) | WiFi std | WiFi RMSE | WiFi availability "
               "| WiFi RMSE/bound | WiFi NEES/dof | all fixes RMSE | all fixes availability |")
    out.append("|---|---|---|---|---|---|---|---|---|---|")
    for (scenario, config), evaluations in sorted(runs.items(), key=run_order):
        if scenario.startswith("table4-1"):
            continue  # the AP table holds them; their fixes are GNSS outdoors
        wifi = [group(e, ["by_module", "wifi"]) for e in evaluations]
        overall = [e.get("overall", {}) for e in evaluations]
        thesis = "; ".join(f"{r['metric']} {r['thesis']}" for r in evaluations[0].get("thesis", [])
                           if not r["metric"].startswith("ap_")) or "–"
        cells = [mean_se([g.get(k) for g in wifi]) for k in ("std_m", "rmse_m", "availability", "crlb_ratio",
                                                            "nees_per_dof")]
        cells += [mean_se([g.get(k) for g in overall]) for k in ("rmse_m", "availability")]
        out.append(f"| {scenario} | {CONFIG_NAMES.get(config, config)} | {thesis} | "
                   + " | ".join(fmt_se(mu, se) for mu, se, _ in cells) + " |")
    out.append("")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("json_dir")
    p.add_argument("--seeds", required=True)
    p.add_argument("--max-duration", default="")
    p.add_argument("--command", default="bench/accuracy-report.sh BUILD_DIR")
    a = p.parse_args()
    runs = load(a.json_dir)
    if not runs:
        sys.exit("accuracy-report.py: no evaluations in " + a.json_dir)
    seeds = a.seeds.split()
    out = ["# Accuracy on held-out seeds", ""]
    if a.max_duration:
        out += [f"**Smoke run: every scenario cut to {a.max_duration} s. These figures are no result.**", ""]
    out += [f"Produced by `{a.command}` (seeds {seeds[0]}-{seeds[-1]}, {len(seeds)} seeds; "
            "the engines were tuned on seeds 1-16 only). Regenerate with that command; the file "
            "is written whole.", "",
            "Engine configuration (docs/eval.md \"Configured as deployed\"): *shipped* is "
            "config/seampos.toml, as a deployment starts; *APs on GNSS/PTP* and *APs on network "
            "time* are config/deploy/ files, a deployment that knows its APs' clocks are synced, "
            "with real-world values (docs/configuration.md \"Deployment files\"); *oracle* writes "
            "the scenario's generating parameters into the engine, a matched-model study that is "
            "never the headline. No configuration reads truth or the simulator's constants.", "",
            "Not yet here: a bound for the AP rows computed from the truth and the world's model "
            "(the locator's own information, eval's `ap_crlb_m`, is not a lower bound and is left "
            "out), and worlds that depart from the engine's model (the mismatch study).", ""]
    table41(runs, out)
    positioning(runs, out)
    print("\n".join(out))


main()
