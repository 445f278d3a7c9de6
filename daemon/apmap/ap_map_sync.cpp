// Engine records ↔ AP map entries, and the once-a-second commit.
#include "daemon/apmap/ap_map_sync.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <system_error>

namespace seampos::daemon {
namespace {

template <int N>
std::array<std::array<double, N>, N> to_array(const Eigen::Matrix<double, N, N>& m) {
    std::array<std::array<double, N>, N> out{};
    for (int r = 0; r < N; ++r) {
        for (int c = 0; c < N; ++c) {
            // Symmetrised: the store keeps the upper triangle and mirrors it.
            out[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)] = 0.5 * (m(r, c) + m(c, r));
        }
    }
    return out;
}

ApClock clock_from_state(const engine::ApClockState& s) {
    ApClock c;
    c.ref_utc_ns = hal::to_ns(s.t_utc);
    c.offset_ns = s.offset_ns;
    // ApClock keeps the fraction in [-1, 1); fold whole ns of a larger one into offset_ns.
    const double whole = std::floor(s.offset_frac_ns);
    c.offset_ns += static_cast<std::int64_t>(whole);
    c.offset_frac_ns = s.offset_frac_ns - whole;
    c.drift_ppb = s.rate_ppb;
    c.cov_ns_ppb = to_array<2>(s.cov_ns_ppb);
    c.includes_propagation = s.includes_propagation;
    return c;
}

std::vector<std::string> union_sorted(const std::vector<std::string>& a, const std::vector<std::string>& b) {
    std::vector<std::string> out = a;
    out.insert(out.end(), b.begin(), b.end());
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

bool is_default_file(const std::string& file) { return file == kDefaultApMapFile; }

}  // namespace

ApMapEntry entry_from_record(const engine::ApRecord& r, const std::optional<engine::LocalFrame>& frame) {
    ApMapEntry e;
    e.bssid = r.bssid;
    e.ssid = r.ssid;
    if (r.location.valid && frame) {
        const Eigen::Vector3d& enu = r.location.ap_enu_m;
        const engine::Geodetic g = frame->to_geodetic(enu);
        e.position = ApPosition{enu.x(), enu.y(), enu.z(), g.lat_deg, g.lon_deg, g.h_m,
                                to_array<3>(r.location.cov_enu_m2)};
        e.hdop = r.location.hdop;
        e.reference_count = static_cast<std::uint32_t>(r.location.reference_count);
        e.outlier_count = static_cast<std::uint32_t>(r.location.outlier_count);
    }
    if (r.clock) e.clock = clock_from_state(*r.clock);
    if (r.last_heard_utc) e.updated_utc_ns = hal::to_ns(*r.last_heard_utc);
    e.devices = r.devices;
    std::sort(e.devices.begin(), e.devices.end());
    return e;
}

std::optional<engine::StoredAp> stored_ap_from_entry(const ApMapEntry& e) {
    if (!e.position) return std::nullopt;
    engine::StoredAp s;
    s.bssid = e.bssid;
    s.ssid = e.ssid;
    s.lat_deg = e.position->lat_deg;
    s.lon_deg = e.position->lon_deg;
    s.h_m = e.position->h_m;
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            s.cov_enu_m2(r, c) = e.position->cov_enu_m2[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
        }
    }
    s.hdop = e.hdop;
    s.reference_count = e.reference_count;
    return s;
}

ApMapEntry merge_entry(const ApMapEntry& stored, const ApMapEntry& live) {
    ApMapEntry out = stored;
    if (!live.ssid.empty()) out.ssid = live.ssid;
    if (live.position) {
        out.position = live.position;
        out.hdop = live.hdop;
        out.reference_count = live.reference_count;
        out.outlier_count = live.outlier_count;
    }
    if (live.clock) out.clock = live.clock;
    out.updated_utc_ns = std::max(stored.updated_utc_ns, live.updated_utc_ns);
    out.devices = union_sorted(stored.devices, live.devices);
    return out;
}

std::vector<ApMapEntry> merge_entries(const std::vector<ApMapEntry>& stored, const std::vector<ApMapEntry>& live) {
    std::map<hal::MacAddress, ApMapEntry> by_bssid;
    for (const auto& s : stored) by_bssid.insert_or_assign(s.bssid, s);
    for (const auto& l : live) {
        const auto it = by_bssid.find(l.bssid);
        if (it == by_bssid.end()) {
            by_bssid.emplace(l.bssid, l);
        } else {
            it->second = merge_entry(it->second, l);
        }
    }
    std::vector<ApMapEntry> out;
    out.reserve(by_bssid.size());
    for (auto& [bssid, e] : by_bssid) out.push_back(std::move(e));
    return out;
}

ApMapSync::ApMapSync(const std::string& file, bool file_given) : file_(file) {
    if (file_.empty()) {
        spdlog::info("AP map: off (daemon.ap_map is empty)");
        return;
    }
    const std::filesystem::path path(file_);
    std::error_code ec;
    if (!file_given && is_default_file(file_) && !std::filesystem::is_directory(path.parent_path(), ec)) {
        spdlog::info("AP map: off ({} does not exist; set daemon.ap_map or --ap-map to keep one)",
                     path.parent_path().string());
        file_.clear();
        return;
    }
    // A path the user chose gets its folder, as the socket does.
    if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
    store_ = std::make_unique<ApMapStore>(path);
    if (store_->is_open()) {
        spdlog::info("AP map: {} ({} entries)", file_, store_->entries().size());
    } else {
        spdlog::warn("AP map: {} not usable ({}); positioning goes on without persistence", file_,
                     store_->last_error());
    }
}

std::string ApMapSync::state() const {
    if (!store_) return "off";
    switch (store_->state()) {
        case ApMapOpenState::Open: return "open";
        case ApMapOpenState::Refused: return "refused";
        case ApMapOpenState::Failed: return "failed";
    }
    return "failed";
}

std::vector<ApMapEntry> ApMapSync::stored() const {
    if (!store_ || !store_->is_open()) return {};
    return store_->entries();
}

void ApMapSync::attach(engine::Engine& engine) {
    seen_revision_ = 0;  // a new engine counts its revisions from 0
    std::size_t given = 0;
    for (const ApMapEntry& e : stored()) {
        if (const auto s = stored_ap_from_entry(e)) {
            engine.load_ap(*s);
            ++given;
        }
    }
    counters_.given_to_engine += given;
    if (given > 0) spdlog::info("AP map: {} located APs given to the engine", given);
}

std::size_t ApMapSync::commit(const engine::Engine& engine) {
    const std::uint64_t revision = engine.wifi().revision();
    if (revision == seen_revision_) return 0;
    if (!store_ || !store_->is_open()) {
        seen_revision_ = revision;  // nowhere to write: the map lives in the engine only
        return 0;
    }
    std::vector<ApMapEntry> batch;
    for (const engine::ApRecord& r : engine.wifi().changed_since(seen_revision_)) {
        const std::optional<ApMapEntry> old = store_->find(r.bssid);
        ApMapEntry live = entry_from_record(r, engine.frame());
        // A record the engine only took from the map and has not re-solved
        // carries the stored position back through the frame: keep the stored bytes.
        if (r.loaded && old) live.position.reset();
        ApMapEntry e = old ? merge_entry(*old, live) : live;
        if (const auto why = validate_entry(e)) {
            ++counters_.invalid_records;
            spdlog::warn("AP map: {} not stored: {}", hal::to_string(e.bssid), *why);
            continue;
        }
        if (old && e == *old) continue;  // nothing new to write
        batch.push_back(std::move(e));
    }
    if (batch.empty()) {
        seen_revision_ = revision;
        return 0;
    }
    if (!store_->upsert(batch)) {
        ++counters_.failed_commits;
        return 0;  // the store logged why; the same changes go again next time
    }
    seen_revision_ = revision;
    ++counters_.commits;
    counters_.committed_entries += batch.size();
    return batch.size();
}

std::vector<ApMapEntry> ApMapSync::current(const engine::Engine& engine) const {
    const std::vector<ApMapEntry> base = stored();
    std::vector<ApMapEntry> live;
    // Not a structured binding: clang 14 cannot capture one in the lambda below.
    for (const auto& item : engine.wifi().aps()) {
        const hal::MacAddress& bssid = item.first;
        const engine::ApRecord& r = item.second;
        ApMapEntry e = entry_from_record(r, engine.frame());
        const bool in_store = std::any_of(base.begin(), base.end(),
                                          [&](const ApMapEntry& s) { return s.bssid == bssid; });
        if (r.loaded && in_store) e.position.reset();
        live.push_back(std::move(e));
    }
    return merge_entries(base, live);
}

}  // namespace seampos::daemon
