#include "tools/eval/eval_config.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "daemon/config/config.hpp"
#include "tools/eval/shipped_config.hpp"
#include "tools/sim/scenario.hpp"

namespace seampos::eval {
namespace {

std::vector<std::string> warning_texts(const daemon::Config& config) {
    std::vector<std::string> out;
    for (const auto& w : config.warnings) out.push_back(w.message());
    return out;
}

// A scenario whose AP clocks are synced to UTC, as the simulator generates
// them: each setting's error and the white-FM wander until the next; clocks
// that all copy one reference clock (Net-time) share its offset.
engine::SyncedApClocks generating_synced_aps(const sim::Scenario& s) {
    engine::SyncedApClocks out;
    if (s.wifi.ap_clock != "synced") return out;
    if (sim::follows_reference_clock(s.wifi)) {
        out.offset_sigma_ns = std::max(1.0, s.wifi.ap_sync_sigma_ns);
        out.shared_reference = true;
        out.reference_sigma_ns = 1.0;
        out.copy_interval_s = s.wifi.ap_resync_s;
        return out;
    }
    const double wander_s2 = s.wifi.clock_noise.h0 * s.wifi.clock_noise.scale / 2.0 * s.wifi.ap_resync_s;
    out.offset_sigma_ns = std::max(1.0, std::hypot(s.wifi.ap_sync_sigma_ns, std::sqrt(wander_s2) * 1e9));
    out.correlation_s = s.wifi.ap_resync_s;
    return out;
}

}  // namespace

EvalEngineConfig load_eval_config(const std::optional<std::filesystem::path>& file) {
    EvalEngineConfig out;
    const daemon::Config config = file ? daemon::load_config(*file)
                                       : daemon::parse_config(kShippedConfigToml, "config/seampos.toml");
    out.engine = config.engine;
    out.source = file ? "file" : "shipped";
    out.file = file ? file->string() : std::string("config/seampos.toml");
    out.warnings = warning_texts(config);
    return out;
}

EvalEngineConfig oracle_config(EvalEngineConfig base, const sim::Scenario& scenario) {
    base.source = "oracle";
    base.engine.wifi.synced_aps = generating_synced_aps(scenario);
    const auto outdoor = scenario.gnss.zones.find("outdoor");
    if (outdoor != scenario.gnss.zones.end()) {
        base.engine.wifi.locator.fix_error_correlation_s = outdoor->second.tau_s;
        base.engine.wifi.ftm.locator.fix_error_correlation_s = outdoor->second.tau_s;
    }
    return base;
}

}  // namespace seampos::eval
