// format_report: the evaluation as plain-text tables for a terminal.
#include <cstdarg>
#include <cstdio>
#include <string>

#include "tools/eval/eval.hpp"

namespace seampos::eval {

namespace {

using nlohmann::json;

void add(std::string& out, const char* fmt, ...) __attribute__((format(printf, 2, 3)));
void add(std::string& out, const char* fmt, ...) {
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    out += buf;
}

// A number in a fixed-width column, "-" for null.
std::string num(const json& v, int width, int decimals) {
    char buf[64];
    if (!v.is_number()) {
        std::snprintf(buf, sizeof buf, "%*s", width, "-");
    } else {
        std::snprintf(buf, sizeof buf, "%*.*f", width, decimals, v.get<double>());
    }
    return buf;
}

std::string text(const json& v) { return v.is_string() ? v.get<std::string>() : std::string("-"); }

void header(std::string& out) {
    add(out, "%-22s %6s %6s %6s %7s %7s %7s %7s %7s %7s %7s %6s %8s\n", "group", "fixes", "epochs",
        "avail", "ttff_s", "rmse_m", "mean_m", "std_m", "cep50_m", "cep95_m", "crlb_m", "ratio",
        "nees/dof");
}

void row(std::string& out, const std::string& name, const json& g) {
    add(out, "%-22s %6s %6s %s %s %s %s %s %s %s %s %s %s\n", name.c_str(),
        std::to_string(g.value("fixes", 0)).c_str(), std::to_string(g.value("epochs", 0)).c_str(),
        num(g["availability"], 6, 3).c_str(), num(g["ttff_s"], 7, 1).c_str(),
        num(g["rmse_m"], 7, 3).c_str(), num(g["mean_m"], 7, 3).c_str(), num(g["std_m"], 7, 3).c_str(),
        num(g["cep50_m"], 7, 3).c_str(), num(g["cep95_m"], 7, 3).c_str(),
        num(g["crlb_rmse_m"], 7, 3).c_str(), num(g["crlb_ratio"], 6, 3).c_str(),
        num(g["nees_per_dof"], 8, 3).c_str());
}

void groups(std::string& out, const json& e) {
    header(out);
    row(out, "overall", e["overall"]);
    const std::pair<const char*, const char*> kinds[] = {
        {"by_module", "module "}, {"by_zone", "zone "}, {"by_device", "device "}};
    for (const auto& [key, prefix] : kinds) {
        if (!e.contains(key)) continue;
        for (const auto& [name, g] : e[key].items()) row(out, prefix + name, g);
    }
}

void thesis(std::string& out, const json& rows) {
    if (rows.empty()) return;
    add(out, "\nthesis table beside ours\n%-40s %-22s %9s %9s %9s %7s  %s\n", "label", "metric", "thesis",
        "ours", "crlb_m", "ratio", "note");
    for (const auto& r : rows) {
        add(out, "%-40s %-22s %s %s %s %s  %s\n", text(r["label"]).c_str(), text(r["metric"]).c_str(),
            num(r["thesis"], 9, 3).c_str(), num(r["ours"], 9, 3).c_str(), num(r.value("crlb", json()), 9, 3).c_str(),
            num(r.value("ratio", json()), 7, 3).c_str(), text(r["note"]).c_str());
    }
}

std::string enu(const json& v) {
    if (!v.is_array() || v.size() != 3) return "(not located)";
    char b[64];
    std::snprintf(b, sizeof b, "%8.2f %8.2f %8.2f", v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
    return b;
}

void ap_overall_row(std::string& out, const std::string& name, const json& o) {
    add(out, "%-10s %7s %7s %7s %7s %7s %7s %8s %3s/%-3s\n", name.c_str(), num(o["ap_error_mean_m"], 7, 3).c_str(),
        num(o["ap_error_std_m"], 7, 3).c_str(), num(o["ap_error_rmse_m"], 7, 3).c_str(),
        num(o["ap_error_max_m"], 7, 3).c_str(), num(o["ap_crlb_m"], 7, 3).c_str(),
        num(o["ap_crlb_ratio"], 7, 3).c_str(), std::to_string(o.value("samples", 0)).c_str(),
        std::to_string(o.value("located", 0)).c_str(), std::to_string(o.value("aps", 0)).c_str());
}

void aps(std::string& out, const json& e) {
    const auto list = e.value("aps", json::array());
    if (list.empty()) return;
    add(out, "\naccess points (main run)\n%-18s %26s %26s %7s %7s %7s %7s %7s %7s %6s\n", "bssid", "true e/n/u m",
        "latest estimate e/n/u m", "final_m", "mean_m", "std_m", "rmse_m", "crlb_m", "ratio", "ttl_s");
    for (const auto& ap : list) {
        add(out, "%-18s %26s %26s %s %s %s %s %s %s %s\n", text(ap["bssid"]).c_str(), enu(ap["true_enu_m"]).c_str(),
            enu(ap["est_enu_m"]).c_str(), num(ap["error_m"], 7, 3).c_str(), num(ap.value("mean_m", json()), 7, 3).c_str(),
            num(ap.value("std_m", json()), 7, 3).c_str(), num(ap.value("rmse_m", json()), 7, 3).c_str(),
            num(ap.value("crlb_rms_m", json()), 7, 3).c_str(), num(ap.value("crlb_ratio", json()), 7, 3).c_str(),
            num(ap.value("first_location_s", json()), 6, 1).c_str());
    }
    add(out, "\nAP error over (device, AP, second) samples\n%-10s %7s %7s %7s %7s %7s %7s %8s %s\n", "run", "mean_m",
        "std_m", "rmse_m", "max_m", "crlb_m", "ratio", "samples", "located");
    if (e.contains("ap_overall")) ap_overall_row(out, "main", e["ap_overall"]);
    const json tests = e.value("wifi_tests", json::object());
    for (const auto& [n, t] : tests.items()) ap_overall_row(out, "test " + n, t["ap_overall"]);
    if (!e.contains("ap_estimates_overall")) return;
    add(out, "\nevery AP estimate, located or not (as the thesis's Table 4-1 counts)\n");
    ap_overall_row(out, "main", e["ap_estimates_overall"]);
    for (const auto& [n, t] : tests.items()) {
        if (t.contains("ap_estimates_overall")) ap_overall_row(out, "test " + n, t["ap_estimates_overall"]);
    }
}

}  // namespace

std::string format_report(const json& e) {
    std::string out;
    const auto& s = e["scenario"];
    add(out, "seampos eval: %s", text(s["name"]).c_str());
    if (s["title"].is_string()) add(out, " - %s", text(s["title"]).c_str());
    if (s["reproduces"].is_string()) add(out, " (%s)", text(s["reproduces"]).c_str());
    out += "\n";
    if (e.contains("run")) {
        const auto& r = e["run"];
        add(out, "%zu devices, %.1f device-seconds, %llu measurements, %llu fixes scored; %.3f s (%s device-s/s)\n\n",
            r.value("devices", std::size_t{0}), r.value("device_seconds", 0.0),
            static_cast<unsigned long long>(r.value("measurements", 0ULL)),
            static_cast<unsigned long long>(r.value("fixes_scored", 0ULL)), r.value("wall_s", 0.0),
            num(r["device_seconds_per_s"], 0, 0).c_str());
    }
    groups(out, e);
    thesis(out, e.value("thesis", json::array()));
    aps(out, e);
    return out;
}

}  // namespace seampos::eval
