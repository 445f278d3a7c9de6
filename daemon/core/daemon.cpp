// The daemon's wiring and main loop. Everything runs on one thread: sources
// call back into on_measurement() from inside the loop, and each fix is
// encoded once and queued to every watching client.
#include "daemon/core/daemon.hpp"

#include <spdlog/spdlog.h>
#include <csignal>

#include "daemon/core/notify.hpp"

namespace seampos::daemon {
namespace {

using namespace std::chrono_literals;
namespace replay = drivers::replay;

constexpr hal::Duration kHousekeepingPeriod = 200ms;
constexpr hal::Duration kDrainTimeout = 2s;
// The AP map is committed, and streamed to "apmap" watchers, at most this often.
constexpr hal::Duration kApMapPeriod = 1s;

ClientLimits limits_from(const DaemonSettings& d) {
    ClientLimits l;
    l.stall_timeout = hal::Duration{static_cast<std::int64_t>(d.client_stall_timeout_s * 1e9)};
    l.queue_max_bytes = d.client_queue_max_bytes;
    l.high_water_bytes = d.client_high_water_bytes;
    l.max_clients = static_cast<std::size_t>(d.max_clients);
    l.max_bad_requests = d.max_bad_requests;
    return l;
}

const char* kind_name(hal::SourceEvent::Kind k) {
    switch (k) {
        case hal::SourceEvent::Kind::Opened: return "opened";
        case hal::SourceEvent::Kind::Lost: return "lost";
        case hal::SourceEvent::Kind::Recovered: return "recovered";
        case hal::SourceEvent::Kind::Finished: return "finished";
    }
    return "unknown";
}

// An edge the mapper kept: used, or held for an NMEA time to name (not dropped
// as doubled, out of order, implausible or gated).
bool edge_kept(engine::MeasurementOutcome outcome) {
    return outcome == engine::MeasurementOutcome::Accepted || outcome == engine::MeasurementOutcome::PpsUnlabelled;
}

}  // namespace

Daemon::Daemon(Config config, ConfigReloader reload)
    : config_(std::move(config)),
      reload_(std::move(reload)),
      signals_({SIGTERM, SIGINT, SIGHUP}),
      engine_(std::make_unique<engine::Engine>(config_.engine)),
      server_(loop_, *this, limits_from(config_.daemon)) {
    // A client closing mid-write must be an EPIPE for that client, not a kill.
    std::signal(SIGPIPE, SIG_IGN);
}

Daemon::~Daemon() = default;

int Daemon::run() {
    started_ = monotonic_now();
    open_recorder();
    open_ap_map();  // before the sources: stored APs are priors for the first beacon
    open_sources();
    open_listeners();
    start_timers();
    loop_.watch(signals_.fd(), EPOLLIN, [this](std::uint32_t) { on_signal(); });
    notify::ready(status_line());
    spdlog::info("seamposd ready: {}", status_line());
    if (replay_ != nullptr && !config_.replay.wait_client) {
        replay_->start(monotonic_now());
        replay_started_ = true;
    }
    while (!should_exit(monotonic_now())) {
        arm_wake_timer();
        loop_.run_once(static_cast<int>(kHousekeepingPeriod.count() / 1'000'000));
        update_backpressure();
    }
    shutdown();
    return 0;
}

void Daemon::open_recorder() {
    if (config_.record.dir.empty()) return;
    recorder_ = std::make_unique<replay::RecordingWriter>(config_.record.dir);
    spdlog::info("recording raw input to {}", config_.record.dir);
}

void Daemon::open_ap_map() {
    ap_map_ = std::make_unique<ApMapSync>(config_.daemon.ap_map, config_.daemon.ap_map_given);
    ap_map_->attach(*engine_);
}

// Commits the engine's AP changes and streams APMAP, each at most once per second.
void Daemon::ap_map_housekeeping(hal::MonoTime now) {
    if (!ap_map_ || now - last_ap_commit_ < kApMapPeriod) return;
    last_ap_commit_ = now;
    ap_map_->commit(*engine_);
    const std::uint64_t revision = engine_->wifi().revision();
    if (apmap_sent_revision_ == revision || !server_.any_in_audience(ClientServer::Audience::ApMap)) return;
    if (now - last_apmap_sent_ < kApMapPeriod) return;
    apmap_sent_revision_ = revision;
    last_apmap_sent_ = now;
    ++counters_["apmap_published"];
    server_.broadcast("", apmap_response(), ClientServer::Audience::ApMap);
}

void Daemon::open_sources() {
    for (const SourceConfig& sc : config_.sources) {
        try {
            add_source(drivers::make_source(sc.spec, *this, recorder_.get()));
        } catch (const drivers::DriverOptionError& e) {
            const auto it = sc.key_lines.find(e.key);
            throw ConfigError(config_.file.string(), it != sc.key_lines.end() ? it->second : sc.line,
                              "source." + e.key, e.what());
        }
        if (recorder_) recorder_->add_device(sc.spec.device);
        add_device(sc.spec.device, sc.spec.driver);
    }
    if (!config_.replay.dir.empty()) {
        replay::ReplayOptions o;
        o.rate = config_.replay.rate;
        o.fast = config_.replay.fast;
        o.device = config_.replay.device;
        auto src = std::make_unique<replay::ReplaySource>(config_.replay.dir, o, *this);
        replay_ = src.get();
        add_device(src->device(), "replay");
        spdlog::info("replaying {} (device {}, {})", config_.replay.dir, src->device(),
                     o.fast ? std::string("as fast as clients read")
                            : "rate " + std::to_string(o.rate));
        add_source(std::move(src));
    }
}

void Daemon::open_listeners() {
    const DaemonSettings& d = config_.daemon;
    server_.add_listener(listen_unix(d.socket, d.socket_mode, d.socket_group));
    if (!d.tcp.empty()) server_.add_listener(listen_tcp(d.tcp, d.tcp_allow_remote));
}

void Daemon::start_timers() {
    loop_.watch(wake_timer_.fd(), EPOLLIN, [this](std::uint32_t) { on_wake_timer(); });
    housekeeping_timer_.arm_every(kHousekeepingPeriod);
    loop_.watch(housekeeping_timer_.fd(), EPOLLIN, [this](std::uint32_t) { on_housekeeping(); });
    if (const auto wd = notify::watchdog_interval()) {
        watchdog_timer_.arm_every(*wd);
        loop_.watch(watchdog_timer_.fd(), EPOLLIN, [this](std::uint32_t) {
            watchdog_timer_.consume();
            notify::watchdog();
        });
        spdlog::info("systemd watchdog: pinging every {} ms",
                     std::chrono::duration_cast<std::chrono::milliseconds>(*wd).count());
    }
}

void Daemon::add_source(std::unique_ptr<hal::Source> source) {
    spdlog::info("source {} opened", source->name());
    sources_.push_back(SourceSlot{std::move(source), -1});
    sync_fd(sources_.back());
}

// A source may close, reopen or change its fd inside any call; follow it.
void Daemon::sync_fd(SourceSlot& slot) {
    const int fd = slot.source->fd();
    if (fd == slot.watched_fd) return;
    if (slot.watched_fd >= 0) loop_.unwatch(slot.watched_fd);
    slot.watched_fd = fd;
    if (fd < 0) return;
    hal::Source* src = slot.source.get();
    loop_.watch(fd, EPOLLIN, [this, src](std::uint32_t) {
        src->on_readable(monotonic_now());
        for (auto& s : sources_) {
            if (s.source.get() == src) sync_fd(s);
        }
    });
}

void Daemon::on_wake_timer() {
    wake_timer_.consume();
    const hal::MonoTime now = monotonic_now();
    for (auto& slot : sources_) {
        const auto at = slot.source->wake_at();
        if (at && *at <= now) {
            slot.source->on_wake(now);
            sync_fd(slot);
        }
    }
}

void Daemon::arm_wake_timer() {
    std::optional<hal::MonoTime> earliest;
    for (const auto& slot : sources_) {
        if (slot.source.get() == replay_ && (!replay_started_ || paused_)) continue;
        const auto at = slot.source->wake_at();
        if (at && (!earliest || *at < *earliest)) earliest = at;
    }
    if (earliest) {
        wake_timer_.arm_at(*earliest);
    } else {
        wake_timer_.disarm();
    }
}

void Daemon::update_backpressure() {
    if (replay_ == nullptr || !config_.replay.fast) return;
    const bool pause = server_.any_above_high_water();
    if (pause != paused_) {
        paused_ = pause;
        replay_->set_paused(pause);
        ++counters_[pause ? "replay_pauses" : "replay_resumes"];
    }
}

void Daemon::on_housekeeping() {
    housekeeping_timer_.consume();
    const hal::MonoTime now = monotonic_now();
    server_.check_stalls(now);
    const auto flush_every = hal::Duration{static_cast<std::int64_t>(config_.record.flush_interval_s * 1e9)};
    if (recorder_ && now - last_flush_ >= flush_every) {
        recorder_->flush();
        last_flush_ = now;
    }
    ap_map_housekeeping(now);
}

void Daemon::on_signal() {
    while (const auto sig = signals_.next()) {
        if (*sig == SIGHUP) {
            reload();
        } else {
            spdlog::info("signal {}: shutting down", *sig);
            stop_ = true;
        }
    }
}

void Daemon::reload() {
    Config next;
    try {
        next = reload_();
    } catch (const std::exception& e) {
        spdlog::error("SIGHUP: config not reloaded: {}", e.what());
        return;
    }
    spdlog::set_level(spdlog::level::from_str(next.daemon.log_level));
    server_.set_limits(limits_from(next.daemon));
    // Every engine setting compares (defaulted ==), so no new key can be missed:
    // build_config fills the keys a file leaves out the same way each time.
    if (next.engine != config_.engine) {
        // What the old engine learnt about APs goes to the map first; the new
        // engine starts from the map as the process does at start-up.
        if (ap_map_) ap_map_->commit(*engine_);
        engine::EngineConfig ec = next.engine;
        // Keep the local frame a running engine anchored itself, so ENU does not jump.
        if (!ec.origin && engine_->frame()) ec.origin = engine_->frame()->origin();
        engine_ = std::make_unique<engine::Engine>(ec);
        if (ap_map_) ap_map_->attach(*engine_);
        apmap_sent_revision_.reset();
        // The clock mappers restart too: they re-converge within a few PPS edges.
        spdlog::info("SIGHUP: engine rebuilt (uere_m {}); clock mappings restart", ec.gnss.uere_m);
    }
    if (next.daemon.socket != config_.daemon.socket || next.daemon.tcp != config_.daemon.tcp ||
        next.sources.size() != config_.sources.size() || next.replay.dir != config_.replay.dir ||
        next.record.dir != config_.record.dir || next.daemon.ap_map != config_.daemon.ap_map) {
        spdlog::warn("SIGHUP: socket, tcp, source, replay, record and ap_map changes need a restart");
    }
    next.daemon.ap_map = config_.daemon.ap_map;
    next.daemon.ap_map_given = config_.daemon.ap_map_given;
    next.daemon.socket = config_.daemon.socket;
    next.daemon.tcp = config_.daemon.tcp;
    next.sources = config_.sources;
    next.replay = config_.replay;
    next.record.dir = config_.record.dir;
    config_ = std::move(next);
    ++counters_["reloads"];
    spdlog::info("SIGHUP: configuration reloaded (log level {})", config_.daemon.log_level);
}

bool Daemon::should_exit(hal::MonoTime now) {
    if (stop_) return true;
    if (replay_ == nullptr || !config_.replay.wait_client || !replay_->finished()) return false;
    // gpsfake-like end: once every client has been sent everything, half-close
    // them and give them a moment to read to the end and hang up.
    if (!drain_deadline_) {
        if (!server_.all_flushed()) return false;
        spdlog::info("replay finished and every client served; exiting");
        server_.begin_drain();
        drain_deadline_ = now + kDrainTimeout;
    }
    return server_.client_count() == 0 || now >= *drain_deadline_;
}

void Daemon::shutdown() {
    notify::stopping();
    if (recorder_) recorder_->flush();
    if (ap_map_) {
        const std::size_t n = ap_map_->commit(*engine_);
        spdlog::info("AP map: {} entries committed at exit", n);
    }
    const auto c = server_.counters();
    spdlog::info("exit: {} fixes published; clients accepted {}, dropped_stalled {}, "
                 "dropped_garbage {}, bad_requests {}",
                 counters_["fixes_published"], c.accepted, c.dropped_stalled, c.dropped_garbage,
                 c.bad_requests);
    server_.close_all();
    for (auto& slot : sources_) {
        if (slot.watched_fd >= 0) loop_.unwatch(slot.watched_fd);
    }
    sources_.clear();
    replay_ = nullptr;
}

void Daemon::on_measurement(const hal::Measurement& m) {
    if (const auto* ev = std::get_if<hal::SourceEvent>(&m)) {
        ++counters_[std::string("source_events_") + kind_name(ev->kind)];
        spdlog::info("source {}: {}{}{}", ev->source, kind_name(ev->kind),
                     ev->detail.empty() ? "" : ": ", ev->detail);
    }
    if (const auto* g = std::get_if<hal::GnssFix>(&m); g != nullptr && !devices_.count(g->device)) {
        add_device(g->device, "nmea");
    }
    // The daemon has no peer link yet: the output's peer messages are dropped.
    const engine::EngineOutput out = engine_->on_measurement(m);
    const std::optional<engine::Fix>& fix = out.published;
    if (const auto* edge = std::get_if<hal::PpsEdge>(&m)) {
        publish_pps(*edge, out.outcome);
    } else if (const auto* g = std::get_if<hal::GnssFix>(&m)) {
        publish_epoch(*g, fix);
    } else if (fix) {
        // A fix from another module (WiFi, from a beacon): the same TPV as GNSS,
        // its "source" says which module made it.
        ++counters_[std::string("fixes_published_") + engine::to_string(fix->source)];
        publish_tpv(*fix);
    }
}

void Daemon::publish_tpv(const engine::Fix& fix) {
    std::optional<double> ept_s;
    if (const auto mapping = engine_->clock_mapping(fix.device)) ept_s = protocol::ept_seconds(*mapping, fix.t_mono);
    ++counters_["fixes_published"];
    server_.broadcast_tpv(fix.device, protocol::encode_tpv(fix, ept_s));
    latest_.insert_or_assign(fix.device, protocol::PublishedFix{fix, ept_s});
}

// gpsd's PPS: the UTC second the edge marks, with the edge's device time. Only
// once the mapper has labelled edges (PPS quality); an NMEA-quality guess of
// the second would be a claim to nanoseconds that the mapping does not have.
void Daemon::publish_pps(const hal::PpsEdge& edge, engine::MeasurementOutcome outcome) {
    const engine::ClockMapper* mapper = engine_->clock(edge.device);
    if (mapper == nullptr || !edge_kept(outcome)) return;
    const auto mapping = mapper->mapping();
    if (!mapping || mapping->quality != engine::TimeQuality::Pps) return;
    const std::int64_t utc_ns = hal::to_ns(mapping->to_utc(edge.t_assert));
    const std::int64_t label_s = (utc_ns + hal::kNsPerSecond / 2) / hal::kNsPerSecond;
    const protocol::TimePair pps{edge.device, hal::utc_from_ns(label_s * hal::kNsPerSecond), edge.t_assert,
                                 protocol::ntp_precision(mapper->config().pps_sigma_ns * 1e-9)};
    ++counters_["pps_published"];
    server_.broadcast(edge.device, protocol::encode_pps(pps), ClientServer::Audience::Pps);
}

// One receiver epoch: its TPV (with "ept" once the clock is mapped), gpsd's
// TOFF (the NMEA time and when it arrived), and the device's CLOCK state.
void Daemon::publish_epoch(const hal::GnssFix& g, const std::optional<engine::Fix>& fix) {
    const auto mapping = engine_->clock_mapping(g.device);
    if (fix) publish_tpv(*fix);
    if (g.t_utc) {
        const engine::ClockMapper* mapper = engine_->clock(g.device);
        const double jitter_s = mapper != nullptr ? mapper->config().nmea_latency_jitter_sigma_ns * 1e-9 : 0.0;
        const protocol::TimePair toff{g.device, *g.t_utc, g.t_rx, protocol::ntp_precision(jitter_s)};
        server_.broadcast(g.device, protocol::encode_toff(toff), ClientServer::Audience::Pps);
    }
    if (mapping) {
        ++counters_["clock_published"];
        server_.broadcast(g.device, protocol::encode_clock(g.device, *mapping), ClientServer::Audience::Json);
    }
}

std::vector<protocol::ClockStatus> Daemon::clock_statuses() const {
    std::vector<protocol::ClockStatus> out;
    for (const auto& [device, mapper] : engine_->clocks()) {
        out.push_back({device, mapper.mapping(), mapper.counters()});
    }
    return out;
}

void Daemon::add_device(const std::string& id, const std::string& driver) {
    devices_.emplace(id, protocol::DeviceInfo{id, driver, realtime_now()});
}

std::vector<protocol::DeviceInfo> Daemon::devices() {
    std::vector<protocol::DeviceInfo> out;
    for (const auto& [id, d] : devices_) out.push_back(d);
    return out;
}

std::string Daemon::poll_response() {
    std::vector<protocol::PublishedFix> latest;
    for (const auto& [id, f] : latest_) latest.push_back(f);
    return protocol::encode_poll(realtime_now(), latest, clock_statuses(), devices_.size());
}

std::string Daemon::status_response() {
    protocol::StatusSnapshot s;
    s.uptime_s = std::chrono::duration<double>(monotonic_now() - started_).count();
    for (const auto& slot : sources_) {
        s.sources.push_back({slot.source->name(), slot.source->fd() >= 0, slot.source->finished(),
                             slot.source->counters()});
    }
    if (recorder_) {
        const auto& w = recorder_->counters();
        s.sources.push_back({"recorder:" + recorder_->dir().string(), true, false,
                             {{"records", w.records, "records written"},
                              {"bytes", w.bytes, "bytes written"},
                              {"dropped", w.dropped,
                               "records a stream cannot hold (unsupported, bad line, bad packet), dropped"},
                              {"write_errors", w.write_errors, "writes that failed"}}});
    }
    protocol::append_counters(s.engine, engine::list_counters(engine_->counters()));
    s.clocks = clock_statuses();
    for (const auto& [k, v] : counters_) s.engine.emplace_back(k, v);
    s.clients = server_.counters();
    s.listeners = server_.listener_descriptions();
    protocol::append_counters(s.wifi, engine::list_counters(engine_->wifi().counters()));
    protocol::append_counters(s.ftm, engine::list_counters(engine_->wifi().ftm_counters()));
    s.ap_map = ap_map_status();
    return protocol::encode_status(s);
}

std::optional<protocol::ApMapStatus> Daemon::ap_map_status() const {
    if (!ap_map_) return std::nullopt;
    protocol::ApMapStatus m;
    m.file = ap_map_->file();
    m.state = ap_map_->state();
    protocol::append_counters(m.counters, list_counters(ap_map_->counters()));
    if (const ApMapStore* store = ap_map_->store()) {
        m.last_error = store->last_error();
        m.entries = store->entries().size();
        m.last_revision = store->last_revision();
        protocol::append_counters(m.counters, list_counters(store->counters()));
    }
    return m;
}

std::string Daemon::apmap_response() {
    if (!ap_map_) return ClientHandler::apmap_response();
    std::string line = encode_apmap(ap_map_->current(*engine_)).dump(
        -1, ' ', /*ensure_ascii=*/true, nlohmann::ordered_json::error_handler_t::replace);
    line += "\r\n";
    return line;
}

void Daemon::on_watch_enabled() {
    if (replay_ != nullptr && !replay_started_) {
        spdlog::info("first watching client: starting the replay");
        replay_->start(monotonic_now());
        replay_started_ = true;
    }
}

std::string Daemon::status_line() const {
    std::string s = std::to_string(sources_.size()) + " source(s)";
    for (const auto& l : server_.listener_descriptions()) s += ", " + l;
    return s;
}

}  // namespace seampos::daemon
