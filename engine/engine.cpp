#include "engine/engine.hpp"

#include <utility>

namespace seampos::engine {

namespace {

std::optional<Geodetic> geodetic_of(const hal::GnssFix& g) {
    if (!g.lat_deg || !g.lon_deg) return std::nullopt;
    if (g.mode != hal::FixMode::Fix2D && g.mode != hal::FixMode::Fix3D) return std::nullopt;
    double h = 0.0;
    if (g.mode == hal::FixMode::Fix3D && g.alt_msl_m) h = *g.alt_msl_m + g.geoid_sep_m.value_or(0.0);
    return Geodetic{*g.lat_deg, *g.lon_deg, h};
}

MeasurementOutcome gnss_outcome(bool dated, bool fixed) {
    if (dated && fixed) return MeasurementOutcome::Accepted;
    if (fixed) return MeasurementOutcome::GnssWithoutTime;
    if (dated) return MeasurementOutcome::GnssWithoutPosition;
    return MeasurementOutcome::GnssWithoutTimeOrPosition;
}

}  // namespace

std::optional<ConfigProblem> EngineConfig::validate() const {
    if (auto problem = wifi.validate()) return problem->within("wifi");
    return std::nullopt;
}

Engine::Engine(EngineConfig config) : config_(config), gnss_fix_(config.gnss), arbiter_(config.wifi.gnss_fresh_s), wifi_(config.wifi) {
    if (config_.origin) frame_.emplace(*config_.origin);
}

EngineOutput Engine::on_measurement(const hal::Measurement& m) {
    ++counters_.measurements;
    // Resolves to one of the on() overloads; there is no generic one to fall into.
    return std::visit([this](const auto& meas) { return on(meas); }, m);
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

EngineOutput Engine::on(const hal::GnssFix& g) {
    EngineOutput out;
    // The epoch's time feeds the clock whether or not it has a position: a
    // receiver without a fix still labels its PPS edges.
    if (g.t_utc) {
        clock_of(g.device).on_gnss_time(g.t_rx, *g.t_utc);
    } else {
        ++counters_.gnss_without_time;
    }
    auto fix = gnss_fix(g);
    out.outcome = gnss_outcome(g.t_utc.has_value(), fix.has_value());
    if (!fix) return out;
    ++counters_.fixes;
    arbiter_.note_gnss(*fix);
    out.candidates.push_back(*fix);
    publish_fix(*fix, out);
    share_observations(fix->device, wifi_.on_gnss_fix(*fix, *frame_), out);
    out.published = std::move(fix);
    return out;
}

// The epoch's position as a Fix in the local frame, anchoring the frame first when needed.
std::optional<Fix> Engine::gnss_fix(const hal::GnssFix& g) {
    if (!frame_) {
        // The first usable fix anchors the local frame (docs/architecture.md: "or the first good fix").
        if (auto origin = geodetic_of(g)) frame_.emplace(*origin);
    }
    auto fix = frame_ ? gnss_fix_.from_gnss(g, *frame_) : std::nullopt;
    if (!fix) ++counters_.gnss_without_position;
    return fix;
}

EngineOutput Engine::on(const hal::PpsEdge& edge) {
    EngineOutput out;
    out.outcome = clock_of(edge.device).on_pps(edge);
    return out;
}

EngineOutput Engine::on(const hal::WifiBeacon& b) {
    return arbitrate_wifi(wifi_.on_beacon(b, clock_mapping(b.device), frame_), MeasurementOutcome::BeaconNotUsed);
}

EngineOutput Engine::on(const hal::WifiRange& r) {
    return arbitrate_wifi(wifi_.on_range(r, clock_mapping(r.device)), MeasurementOutcome::RangeNotUsed);
}

// The sky feeds the SILS geometry, source events the daemon, IMU samples
// UNILS; until those modules land the engine only says so.
EngineOutput Engine::on(const hal::GnssSky&) { return {}; }
EngineOutput Engine::on(const hal::SourceEvent&) { return {}; }
EngineOutput Engine::on(const hal::ImuSample&) { return {}; }

// WiFi's candidate (beacon TOA or FTM) goes to the arbiter (engine/core/arbiter.hpp).
EngineOutput Engine::arbitrate_wifi(WifiOutput wifi, MeasurementOutcome not_used) {
    EngineOutput out;
    out.outcome = wifi.used ? MeasurementOutcome::Accepted : not_used;
    if (!wifi.fix) return out;
    out.candidates.push_back(*wifi.fix);
    if (!arbiter_.publishes(*wifi.fix)) return out;
    ++counters_.fixes;
    ++counters_.wifi_fixes;
    out.published = std::move(wifi.fix);
    return out;
}

void Engine::send(PeerMessage message, EngineOutput& out) {
    message.sequence = ++peer_sequence_;
    out.peer_messages.push_back(std::move(message));
    ++counters_.peer_sent;
}

void Engine::share_observations(const std::string& device, std::vector<PeerApObservation> observations,
                                EngineOutput& out) {
    for (auto& o : observations) {
        PeerMessage m;
        m.sender = device;
        m.body = std::move(o);
        send(std::move(m), out);
    }
}

void Engine::publish_fix(const Fix& fix, EngineOutput& out) {
    // Peers need a dated fix: without UTC they cannot relate it to their own time.
    if (!fix.t_utc) return;
    PeerMessage m;
    m.sender = fix.device;
    m.body = PeerGnssFix{*fix.t_utc, fix.lat_deg, fix.lon_deg,
                         fix.alt_hae_m.value_or(frame_ ? frame_->origin().h_m : 0.0), fix.cov_enu_m2};
    send(std::move(m), out);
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
