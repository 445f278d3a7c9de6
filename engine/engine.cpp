#include "engine/engine.hpp"

#include <type_traits>

namespace seampos::engine {

namespace {

std::optional<Geodetic> geodetic_of(const hal::GnssFix& g) {
    if (!g.lat_deg || !g.lon_deg) return std::nullopt;
    if (g.mode != hal::FixMode::Fix2D && g.mode != hal::FixMode::Fix3D) return std::nullopt;
    double h = 0.0;
    if (g.mode == hal::FixMode::Fix3D && g.alt_msl_m) h = *g.alt_msl_m + g.geoid_sep_m.value_or(0.0);
    return Geodetic{*g.lat_deg, *g.lon_deg, h};
}

}  // namespace

std::optional<ConfigProblem> EngineConfig::validate() const {
    if (auto problem = wifi.validate()) return problem->within("wifi");
    return std::nullopt;
}

Engine::Engine(EngineConfig config) : config_(config), gnss_fix_(config.gnss), arbiter_(config.wifi.gnss_fresh_s), wifi_(config.wifi) {
    if (config_.origin) frame_.emplace(*config_.origin);
}

std::optional<Fix> Engine::on_measurement(const hal::Measurement& m) {
    ++counters_.measurements;
    return std::visit(
        [this](const auto& meas) -> std::optional<Fix> {
            using T = std::decay_t<decltype(meas)>;
            if constexpr (std::is_same_v<T, hal::GnssFix>) {
                return on_gnss(meas);
            } else if constexpr (std::is_same_v<T, hal::PpsEdge>) {
                clock_of(meas.device).on_pps(meas);
                return std::nullopt;
            } else if constexpr (std::is_same_v<T, hal::WifiBeacon>) {
                return on_beacon(meas);
            } else if constexpr (std::is_same_v<T, hal::WifiRange>) {
                return arbitrate_wifi(wifi_.on_range(meas, clock_mapping(meas.device)));
            } else {
                return std::nullopt;  // sky and source events feed later modules
            }
        },
        m);
}

ClockMapper& Engine::clock_of(const std::string& device) {
    auto it = clocks_.find(device);
    if (it == clocks_.end()) it = clocks_.emplace(device, ClockMapper(config_.time)).first;
    return it->second;
}

const ClockMapper* Engine::clock(const std::string& device) const {
    const auto it = clocks_.find(device);
    return it == clocks_.end() ? nullptr : &it->second;
}

std::optional<ClockMapping> Engine::clock_mapping(const std::string& device) const {
    const ClockMapper* m = clock(device);
    return m != nullptr ? m->mapping() : std::nullopt;
}

std::optional<Fix> Engine::on_gnss(const hal::GnssFix& g) {
    // The epoch's time feeds the clock whether or not it has a position: a
    // receiver without a fix still labels its PPS edges.
    if (g.t_utc) {
        clock_of(g.device).on_gnss_time(g.t_rx, *g.t_utc);
    } else {
        ++counters_.gnss_without_time;
    }
    if (!frame_) {
        // The first usable fix anchors the local frame (docs/architecture.md: "or the first good fix").
        if (auto origin = geodetic_of(g)) frame_.emplace(*origin);
    }
    if (!frame_) {
        ++counters_.gnss_without_position;
        return std::nullopt;
    }
    auto fix = gnss_fix_.from_gnss(g, *frame_);
    if (!fix) {
        ++counters_.gnss_without_position;
        return std::nullopt;
    }
    ++counters_.fixes;
    arbiter_.note_gnss(*fix);
    keep_module_fix(*fix);
    publish_fix(*fix);
    share_observations(fix->device, wifi_.on_gnss_fix(*fix, *frame_));
    return fix;
}

std::optional<Fix> Engine::on_beacon(const hal::WifiBeacon& b) {
    return arbitrate_wifi(wifi_.on_beacon(b, clock_mapping(b.device), frame_));
}

// WiFi's candidate (beacon TOA or FTM) goes to the arbiter (engine/core/arbiter.hpp).
std::optional<Fix> Engine::arbitrate_wifi(WifiOutput out) {
    if (!out.fix) return std::nullopt;
    keep_module_fix(*out.fix);
    if (!arbiter_.publishes(*out.fix)) return std::nullopt;
    ++counters_.fixes;
    ++counters_.wifi_fixes;
    return out.fix;
}

void Engine::share_observations(const std::string& device, std::vector<PeerApObservation> observations) {
    if (peer_link_ == nullptr) return;
    for (auto& o : observations) {
        PeerMessage m;
        m.sender = device;
        m.sequence = ++peer_sequence_;
        m.body = std::move(o);
        peer_link_->publish(m);
        ++counters_.peer_sent;
    }
}

// Bounded: a caller that never takes them (the daemon) must not grow memory.
void Engine::keep_module_fix(const Fix& fix) {
    constexpr std::size_t kMaxKept = 1024;
    if (module_fixes_.size() >= kMaxKept) module_fixes_.erase(module_fixes_.begin());
    module_fixes_.push_back(fix);
}

std::vector<Fix> Engine::take_module_fixes() {
    std::vector<Fix> out;
    out.swap(module_fixes_);
    return out;
}

void Engine::publish_fix(const Fix& fix) {
    // Peers need a dated fix: without UTC they cannot relate it to their own time.
    if (peer_link_ == nullptr || !fix.t_utc) return;
    PeerMessage m;
    m.sender = fix.device;
    m.sequence = ++peer_sequence_;
    m.body = PeerGnssFix{*fix.t_utc, fix.lat_deg, fix.lon_deg,
                         fix.alt_hae_m.value_or(frame_ ? frame_->origin().h_m : 0.0), fix.cov_enu_m2};
    peer_link_->publish(m);
    ++counters_.peer_sent;
}

void Engine::on_peer_message(const PeerMessage& message) {
    auto& last = peer_last_sequence_[message.sender];
    // A sequence not above the last one seen is a duplicate or a replay.
    if (message.version != kPeerMessageVersion || message.sequence <= last) {
        ++counters_.peer_dropped;
        return;
    }
    last = message.sequence;
    ++counters_.peer_received;
    if (const auto* f = std::get_if<PeerGnssFix>(&message.body)) {
        peer_fixes_[message.sender] = *f;
    } else if (const auto* o = std::get_if<PeerApObservation>(&message.body); o && frame_) {
        wifi_.on_peer_observation(message.sender, *o, *frame_);
    }
}

}  // namespace seampos::engine
