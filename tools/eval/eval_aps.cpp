#include "tools/eval/eval_aps.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <regex>
#include <set>

#include "engine/estimation/crlb.hpp"
#include "hal/units.hpp"
#include "tools/sim/ap_clock.hpp"
#include "tools/sim/scenario.hpp"

namespace seampos::eval {

namespace {

constexpr double kC_mps = hal::kSpeedOfLightMps;
constexpr double kC_m_per_ns = kC_mps * 1e-9;

struct Stats {
    std::optional<double> mean, stdev, rmse;
};

// Mean, sample std (n − 1; 0 for one value) and RMS of values.
Stats stats(const std::vector<double>& v) {
    Stats s;
    if (v.empty()) return s;
    double sum = 0.0, sum2 = 0.0;
    for (double x : v) { sum += x; sum2 += x * x; }
    const double n = static_cast<double>(v.size());
    s.mean = sum / n;
    s.rmse = std::sqrt(sum2 / n);
    double dev2 = 0.0;
    for (double x : v) dev2 += (x - *s.mean) * (x - *s.mean);
    s.stdev = v.size() > 1 ? std::sqrt(dev2 / (n - 1.0)) : 0.0;
    return s;
}

double horizontal_error(const ApSample& s, const Eigen::Vector3d& truth) {
    return (s.est_enu_m.head<2>() - truth.head<2>()).norm();
}

// Sums for the bound over the samples that have one: RMS bound and the RMSE of the same samples.
struct BoundSums {
    double bound2 = 0.0, err2 = 0.0;
    std::size_t n = 0;
    void add(const ApSample& s, double err) {
        if (!s.bound_m || !std::isfinite(*s.bound_m)) return;
        bound2 += *s.bound_m * *s.bound_m;
        err2 += err * err;
        ++n;
    }
    std::optional<double> rms() const { return n ? std::optional(std::sqrt(bound2 / static_cast<double>(n))) : std::nullopt; }
    std::optional<double> ratio() const {
        const auto b = rms();
        if (!b || !(*b > 0.0)) return std::nullopt;
        return std::sqrt(err2 / static_cast<double>(n)) / *b;
    }
};

ApRow score_ap(const ApTruth& ap, const std::vector<const ApSample*>& mine, std::int64_t t0_ns) {
    ApRow r;
    r.bssid = ap.bssid;
    r.true_enu_m = ap.enu_m;
    r.samples = mine.size();
    if (mine.empty()) return r;
    std::vector<double> errors;
    BoundSums bounds;
    std::map<std::string, const ApSample*> last_by_device;
    const ApSample* latest = nullptr;
    std::int64_t first_ns = mine.front()->t_utc_ns;
    for (const auto* s : mine) {
        const double e = horizontal_error(*s, ap.enu_m);
        errors.push_back(e);
        bounds.add(*s, e);
        last_by_device[s->device] = s;
        first_ns = std::min(first_ns, s->t_utc_ns);
        if (latest == nullptr || s->t_utc_ns > latest->t_utc_ns) latest = s;
    }
    const Stats st = stats(errors);
    r.mean_m = st.mean;
    r.std_m = st.stdev;
    r.rmse_m = st.rmse;
    r.est_enu_m = latest->est_enu_m;
    double final_sum = 0.0;
    for (const auto& [dev, s] : last_by_device) {
        final_sum += horizontal_error(*s, ap.enu_m);
        r.devices.push_back(dev);
    }
    r.final_error_m = final_sum / static_cast<double>(last_by_device.size());
    r.first_location_s = static_cast<double>(first_ns - t0_ns) * 1e-9;
    r.crlb_rms_m = bounds.rms();
    r.crlb_ratio = bounds.ratio();
    r.bound_samples = bounds.n;
    return r;
}

nlohmann::json opt(const std::optional<double>& v) {
    return v && std::isfinite(*v) ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

std::string upper(std::string s) {
    for (auto& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return s;
}

ApMetrics ap_metrics(const std::vector<ApSample>& samples, const std::vector<ApTruth>& aps,
                     std::int64_t t0_ns) {
    ApMetrics m;
    m.overall.aps = aps.size();
    std::map<std::string, std::vector<const ApSample*>> by_ap;
    for (const auto& s : samples) by_ap[upper(s.bssid)].push_back(&s);
    std::vector<double> errors;
    BoundSums bounds;
    std::set<std::string> known;
    for (const auto& ap : aps) {
        const std::string key = upper(ap.bssid);
        known.insert(key);
        const auto it = by_ap.find(key);
        const std::vector<const ApSample*> none;
        const auto& mine = it == by_ap.end() ? none : it->second;
        m.rows.push_back(score_ap(ap, mine, t0_ns));
        if (!mine.empty()) ++m.overall.located;
        for (const auto* s : mine) {
            const double e = horizontal_error(*s, ap.enu_m);
            errors.push_back(e);
            bounds.add(*s, e);
        }
    }
    for (const auto& [key, list] : by_ap) {
        if (!known.count(key)) m.overall.unknown_samples += list.size();
    }
    const Stats st = stats(errors);
    m.overall.ap_error_mean_m = st.mean;
    m.overall.ap_error_std_m = st.stdev;
    m.overall.ap_error_rmse_m = st.rmse;
    for (const auto& r : m.rows) {
        if (r.final_error_m) m.overall.ap_error_max_m = std::max(m.overall.ap_error_max_m.value_or(0.0), *r.final_error_m);
    }
    m.overall.ap_crlb_m = bounds.rms();
    m.overall.ap_crlb_ratio = bounds.ratio();
    m.overall.samples = errors.size();
    m.overall.bound_samples = bounds.n;
    return m;
}

nlohmann::json to_json(const ApRow& r) {
    return {{"bssid", r.bssid}, {"true_enu_m", vec(r.true_enu_m)},
            {"est_enu_m", r.est_enu_m ? vec(*r.est_enu_m) : nlohmann::json(nullptr)},
            {"error_m", opt(r.final_error_m)}, {"mean_m", opt(r.mean_m)}, {"std_m", opt(r.std_m)},
            {"rmse_m", opt(r.rmse_m)}, {"first_location_s", opt(r.first_location_s)},
            {"crlb_rms_m", opt(r.crlb_rms_m)}, {"crlb_ratio", opt(r.crlb_ratio)},
            {"samples", r.samples}, {"bound_samples", r.bound_samples}, {"devices", r.devices}};
}

nlohmann::json to_json(const ApOverall& o) {
    return {{"ap_error_mean_m", opt(o.ap_error_mean_m)}, {"ap_error_std_m", opt(o.ap_error_std_m)},
            {"ap_error_rmse_m", opt(o.ap_error_rmse_m)}, {"ap_error_max_m", opt(o.ap_error_max_m)},
            {"ap_crlb_m", opt(o.ap_crlb_m)}, {"ap_crlb_ratio", opt(o.ap_crlb_ratio)},
            {"samples", o.samples}, {"bound_samples", o.bound_samples}, {"located", o.located},
            {"aps", o.aps}, {"unknown_samples", o.unknown_samples}};
}

ApFinal ap_final(const ApMetrics& estimates) {
    ApFinal f;
    f.aps = estimates.rows.size();
    std::vector<double> errors;
    for (const auto& r : estimates.rows) {
        f.errors_m.push_back(r.final_error_m);
        if (!r.final_error_m) continue;
        errors.push_back(*r.final_error_m);
        f.ap_error_max_m = std::max(f.ap_error_max_m.value_or(0.0), *r.final_error_m);
    }
    f.solved = errors.size();
    const Stats st = stats(errors);
    f.ap_error_mean_m = st.mean;
    f.ap_error_std_m = st.stdev;
    f.ap_error_rmse_m = st.rmse;
    return f;
}

nlohmann::json to_json(const ApFinal& f) {
    nlohmann::json errors = nlohmann::json::array();
    for (const auto& e : f.errors_m) errors.push_back(opt(e));
    return {{"ap_error_mean_m", opt(f.ap_error_mean_m)}, {"ap_error_std_m", opt(f.ap_error_std_m)},
            {"ap_error_rmse_m", opt(f.ap_error_rmse_m)}, {"ap_error_max_m", opt(f.ap_error_max_m)},
            {"errors_m", errors}, {"solved", f.solved}, {"aps", f.aps},
            {"availability", f.aps > 0 ? nlohmann::json(static_cast<double>(f.solved) / static_cast<double>(f.aps))
                                       : nlohmann::json(nullptr)}};
}

std::optional<int> thesis_test_of(const std::string& label) {
    static const std::regex re(R"((^|[^A-Za-z])test ([1-4])($|[^0-9]))", std::regex::icase);
    std::smatch m;
    if (!std::regex_search(label, m, re)) return std::nullopt;
    return m[2].str()[0] - '0';
}

double beacon_range_sigma_m(const sim::Scenario& scenario, std::optional<int> freq_mhz) {
    constexpr double kQuant_1ns2 = 1.0 / 12.0;           // (1 ns)²/12
    constexpr double kQuant_1us2 = 1000.0 * 1000.0 / 12.0;  // (1 µs)²/12 in ns²
    if (scenario.error_model == sim::ErrorModel::Realistic) {
        // iwlwifi's declared accuracy (docs/sim-wifi.md): CCK at 2.4 GHz, OFDM at 5 GHz.
        const double a_ns = freq_mhz && *freq_mhz >= 4900 ? 8000.0 : 22000.0;
        return kC_m_per_ns * std::sqrt(a_ns * a_ns + 2.0 * kQuant_1us2);
    }
    const auto& w = scenario.wifi;
    const double ref_ns = w.time_reference == "network" ? w.network_time_sigma_ns : w.gnss_time_sigma_ns;
    return kC_m_per_ns * std::sqrt(ref_ns * ref_ns + kQuant_1ns2);
}

namespace {

// A UTC-synced AP's clock error is one draw per setting (docs/sim-wifi.md),
// common to all its beacons between two settings, and a device that does not
// observe it (indoors) knows it only to the setting's σ: one row per AP and
// setting, its beacons averaged (σ²/n) plus c²·σ_setting² (wifi_fix_bound). A
// position window that spans a setting holds two independent draws. FTM rows
// keep their own. The setting of a beacon, by its transmit time:
std::int64_t setting_of(const HeardBeacon& b, const sim::Scenario& scenario) {
    if (!b.t_tx_ap) return 0;
    const auto spec = std::find_if(scenario.aps.begin(), scenario.aps.end(),
                                   [&](const sim::ApSpec& a) { return upper(a.bssid) == upper(b.bssid); });
    const int interval_tu = spec != scenario.aps.end() ? spec->beacon_interval_tu : 100;
    const std::int64_t period_ns = sim::ApClock::setting_period_ns(scenario.wifi.ap_resync_s, interval_tu * 1024e-6);
    if (period_ns <= 0) return 0;
    const std::int64_t since = hal::to_ns(*b.t_tx_ap) - scenario.utc_start_ns;
    return since >= 0 ? since / period_ns : -1 - (-since - 1) / period_ns;
}

}  // namespace

std::optional<double> wifi_fix_bound(const std::vector<HeardBeacon>& heard,
                                     const std::map<std::string, Eigen::Vector3d>& ap_truth,
                                     const Eigen::Vector3d& device_true_m, const sim::Scenario& scenario,
                                     bool with_bias) {
    std::vector<Eigen::Vector3d> anchors;
    std::vector<double> sigma;
    // Synced clocks: one row per (AP, setting), Σ 1/σ² of its beacons.
    std::map<std::pair<std::string, std::int64_t>, std::pair<Eigen::Vector3d, double>> settings;
    const bool synced = scenario.wifi.ap_clock == "synced";
    const bool shared_reference = sim::follows_reference_clock(scenario.wifi);
    std::vector<bool> on_reference;
    for (const auto& b : heard) {
        const auto it = ap_truth.find(upper(b.bssid));
        if (it == ap_truth.end()) continue;
        const double s = b.ftm ? scenario.wifi.ftm_sigma_m : beacon_range_sigma_m(scenario, b.freq_mhz);
        if (synced && !b.ftm && !shared_reference) {
            auto& [at, info] = settings[{it->first, setting_of(b, scenario)}];
            at = it->second;
            info += 1.0 / (s * s);
            continue;
        }
        anchors.push_back(it->second);
        sigma.push_back(s);
        on_reference.push_back(shared_reference && !b.ftm);
    }
    const double clock_m = kC_m_per_ns * scenario.wifi.ap_sync_sigma_ns;
    for (const auto& [key, row] : settings) {
        anchors.push_back(row.first);
        sigma.push_back(std::sqrt(1.0 / row.second + clock_m * clock_m));
    }
    if (anchors.empty()) return std::nullopt;
    // APs all set to one reference clock (Net-time): its error from UTC is one
    // draw common to every beacon of the window (its drift over a window is a
    // few ns), a bias with that prior; unknown when the device solves its own.
    const auto bound = with_bias          ? engine::crlb::pseudorange_bound(anchors, device_true_m, sigma, 2)
                       : shared_reference ? engine::crlb::common_error_bound(anchors, device_true_m, sigma, on_reference, clock_m, 2)
                                          : engine::crlb::toa_bound(anchors, device_true_m, sigma, 2);
    if (!bound.bounded) return std::nullopt;
    return engine::crlb::finite(bound.horizontal_rmse_m);
}

}  // namespace seampos::eval
