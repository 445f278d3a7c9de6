#include "tools/eval/eval_replay.hpp"

#include <cmath>
#include <cstdio>
#include <deque>
#include <map>
#include <memory>
#include <queue>
#include <utility>

#include "drivers/replay/replay_source.hpp"
#include "tools/eval/eval_peer_bus.hpp"

namespace seampos::eval {

namespace fs = std::filesystem;

std::int64_t measurement_mono_ns(const hal::Measurement& m) {
    return std::visit(
        [](const auto& x) -> std::int64_t {
            // Every measurement type names its device-clock time one of these ways;
            // a new type that names it differently fails to compile here.
            if constexpr (requires { x.t_rx; }) return hal::to_ns(x.t_rx);
            else if constexpr (requires { x.t_assert; }) return hal::to_ns(x.t_assert);
            else return hal::to_ns(x.t);
        },
        m);
}

namespace {

// Primes a device's buffer with at most this many measurements while looking
// for its first dated GNSS epoch (the device-clock to UTC offset used to merge).
constexpr std::size_t kMaxPrime = 100'000;

struct Buffer final : hal::MeasurementSink {
    std::deque<hal::Measurement> queue;
    void on_measurement(const hal::Measurement& m) override { queue.push_back(m); }
};

bool has_geometry(const hal::GnssSky& sky) {
    int n = 0;
    for (const auto& s : sky.satellites) n += (s.used && s.azimuth_deg && s.elevation_deg) ? 1 : 0;
    return n >= 4;
}

struct Device {
    Buffer buffer;
    std::unique_ptr<drivers::replay::ReplaySource> source;
    std::unique_ptr<engine::Engine> engine;
    std::size_t peer_endpoint = 0;  // on the recording's InProcessPeerBus
    std::int64_t offset_ns = 0;  // added to device time to order devices against each other
    std::optional<hal::GnssSky> geometry;
    struct Beacon {
        std::int64_t t_rx_ns = 0;
        HeardBeacon heard;
    };
    std::deque<Beacon> beacons;       // the last window_ns of beacons (WiFi fix bounds)
    std::int64_t window_ns = 0;
    std::optional<std::int64_t> last_second;  // UTC second last sampled
    // A located AP's bound is that of the locator state that placed it: a
    // record keeps its location while the locator moves on (a new clock
    // window, a solution that does not count), and that state's bound is not
    // the location's.
    struct LocatedBound {
        Eigen::Vector3d ap_enu_m = Eigen::Vector3d::Zero();
        std::optional<double> bound_m;
    };
    std::map<std::string, LocatedBound> located_bounds;

    // Runs the replay driver until it has emitted something or is finished.
    bool fill() {
        while (buffer.queue.empty() && !source->finished()) {
            source->on_wake(source->wake_at().value_or(hal::MonoTime{}));
        }
        return !buffer.queue.empty();
    }
    std::optional<std::int64_t> first_dated_offset() {
        for (std::size_t i = 0; i < kMaxPrime; ++i) {
            while (i >= buffer.queue.size()) {
                if (source->finished()) return std::nullopt;
                source->on_wake(source->wake_at().value_or(hal::MonoTime{}));
            }
            if (const auto* g = std::get_if<hal::GnssFix>(&buffer.queue[i]); g && g->t_utc) {
                return hal::to_ns(*g->t_utc) - hal::to_ns(g->t_rx);
            }
        }
        return std::nullopt;
    }
};

// Device clocks differ by their boot times; each is shifted by its own first
// UTC - monotonic offset. A device with no dated epoch is aligned at its first
// measurement with the earliest dated device (docs/eval.md).
void align_devices(std::vector<Device>& devices) {
    std::vector<std::optional<std::int64_t>> offsets;
    std::optional<std::int64_t> earliest_utc;
    for (auto& d : devices) {
        offsets.push_back(d.first_dated_offset());
        if (offsets.back() && d.fill()) {
            const std::int64_t t = measurement_mono_ns(d.buffer.queue.front()) + *offsets.back();
            if (!earliest_utc || t < *earliest_utc) earliest_utc = t;
        }
    }
    for (std::size_t i = 0; i < devices.size(); ++i) {
        if (offsets[i]) {
            devices[i].offset_ns = *offsets[i];
        } else if (devices[i].fill()) {
            devices[i].offset_ns = earliest_utc.value_or(0) - measurement_mono_ns(devices[i].buffer.queue.front());
        }
    }
}

FixRecord dated(engine::Fix fix, const Device& d) {
    FixRecord r;
    if (fix.t_utc) {
        r.t_utc_ns = hal::to_ns(*fix.t_utc);
    } else if (auto mapping = d.engine->clock_mapping(fix.device)) {
        r.t_utc_ns = hal::to_ns(mapping->to_utc(fix.t_mono));
    }
    r.geometry = d.geometry;
    if (fix.source == engine::FixSource::Wifi) {
        const std::int64_t t = hal::to_ns(fix.t_mono);
        for (const auto& b : d.beacons) {
            if (b.t_rx_ns > t - d.window_ns && b.t_rx_ns <= t) r.heard.push_back(b.heard);
        }
    }
    r.fix = std::move(fix);
    return r;
}

// The decoder emits an epoch's sky right after its fix: attach it to the
// published fix and to the module GNSS fixes of that epoch.
void attach_sky(const hal::GnssSky& sky, Device& d, DeviceRun& run) {
    const bool geometry = has_geometry(sky);
    auto attach = [&](FixRecord& r) {
        r.sky = sky;
        if (geometry) r.geometry = sky;
    };
    if (!run.fixes.empty() && run.fixes.back().fix.t_mono == sky.t_rx) attach(run.fixes.back());
    for (auto it = run.module_fixes.rbegin(); it != run.module_fixes.rend() && it->fix.t_mono == sky.t_rx; ++it) {
        if (it->fix.source == engine::FixSource::Gnss) attach(*it);
    }
    if (geometry) d.geometry = sky;
}

void note_heard(std::int64_t t, HeardBeacon heard, Device& d) {
    d.beacons.push_back({t, std::move(heard)});
    while (!d.beacons.empty() && d.beacons.front().t_rx_ns <= t - d.window_ns) d.beacons.pop_front();
}

// The TOA locators' current solutions, located or not (a stored position that
// no window has solved yet is no estimate of the run's).
void sample_estimates(std::int64_t t_utc_ns, Device& d, DeviceRun& run, const ReplayOptions& options) {
    for (const auto& [bssid, rec] : d.engine->wifi().aps()) {
        const auto* locator = d.engine->wifi().locator(bssid);
        if (locator == nullptr || !locator->solution().valid || locator->solution().reference_count == 0) continue;
        ApSample s{run.id, t_utc_ns, hal::to_string(bssid), locator->solution().ap_enu_m, std::nullopt};
        const auto truth = options.ap_truth.find(upper(s.bssid));
        if (truth != options.ap_truth.end()) s.bound_m = locator->position_bound_m(truth->second);
        run.ap_estimate_samples.push_back(std::move(s));
    }
}

// Every whole UTC second the device's clock crosses: its engine's located APs.
void sample_aps(const hal::Measurement& m, Device& d, DeviceRun& run, const ReplayOptions& options) {
    const auto mapping = d.engine->clock_mapping(run.id);
    if (!mapping) return;
    const std::int64_t t_utc = hal::to_ns(mapping->to_utc(hal::mono_from_ns(measurement_mono_ns(m))));
    const std::int64_t second = t_utc / hal::kNsPerSecond;
    if (d.last_second && second <= *d.last_second) return;
    d.last_second = second;
    const std::size_t estimates_from = run.ap_estimate_samples.size();
    sample_estimates(second * hal::kNsPerSecond, d, run, options);
    // A TOA-located AP's bound: the locator's when the location changed (its
    // estimate sample's, computed once), kept while the location stays.
    const auto toa_bound = [&](const std::string& bssid, const engine::ApLocator& locator, const Eigen::Vector3d& truth,
                               const Eigen::Vector3d& located_m) {
        const auto [it, first] = d.located_bounds.try_emplace(bssid);
        auto& kept = it->second;
        if (!first && kept.ap_enu_m == located_m) return kept.bound_m;  // unbounded stays so too
        kept = {located_m, std::nullopt};
        for (std::size_t i = estimates_from; i < run.ap_estimate_samples.size() && !kept.bound_m; ++i) {
            if (run.ap_estimate_samples[i].bssid == bssid) kept.bound_m = run.ap_estimate_samples[i].bound_m;
        }
        if (!kept.bound_m) kept.bound_m = locator.position_bound_m(truth);
        return kept.bound_m;
    };
    for (const auto& [bssid, rec] : d.engine->wifi().aps()) {
        if (!rec.location.valid) continue;
        ApSample s{run.id, second * hal::kNsPerSecond, hal::to_string(bssid), rec.location.ap_enu_m, std::nullopt};
        const auto truth = options.ap_truth.find(upper(s.bssid));
        const auto* locator = d.engine->wifi().locator(bssid);
        const auto* ftm = d.engine->wifi().ftm_locator(bssid);  // FTM-located: the FTM bound
        if (truth != options.ap_truth.end() && rec.location_source == engine::ApLocationSource::Ftm && ftm) {
            s.bound_m = ftm->position_bound_m(truth->second);
        } else if (truth != options.ap_truth.end() && locator != nullptr) {
            s.bound_m = toa_bound(s.bssid, *locator, truth->second, rec.location.ap_enu_m);
        }
        run.ap_samples.push_back(std::move(s));
    }
}

// Runs one measurement through its device's engine; its peer messages are
// queued on `bus` for the caller to deliver once this measurement is done.
void record(const hal::Measurement& m, Device& d, DeviceRun& run, const ReplayOptions& options,
            InProcessPeerBus& bus) {
    const std::int64_t t = measurement_mono_ns(m);
    if (!run.first_mono_ns) run.first_mono_ns = t;
    run.last_mono_ns = t;
    ++run.measurements;
    if (const auto* sky = std::get_if<hal::GnssSky>(&m)) attach_sky(*sky, d, run);
    if (const auto* b = std::get_if<hal::WifiBeacon>(&m)) {
        note_heard(hal::to_ns(b->t_rx), {hal::to_string(b->bssid), b->freq_mhz, false, b->t_tx_ap}, d);
    } else if (const auto* r = std::get_if<hal::WifiRange>(&m)) {
        note_heard(hal::to_ns(r->t), {hal::to_string(r->bssid), std::nullopt, true, std::nullopt}, d);
    }
    engine::EngineOutput out = d.engine->on_measurement(m);
    for (auto& f : out.candidates) run.module_fixes.push_back(dated(std::move(f), d));
    if (out.published) run.fixes.push_back(dated(std::move(*out.published), d));
    bus.send(d.peer_endpoint, std::move(out.peer_messages));
    sample_aps(m, d, run, options);
}

engine::StoredAp stored_ap(const ApTruth& ap, const engine::LocalFrame& frame, double sigma_m) {
    engine::StoredAp s;
    if (const auto bssid = hal::MacAddress::parse(ap.bssid)) s.bssid = *bssid;
    const auto g = frame.to_geodetic(ap.enu_m);
    s.lat_deg = g.lat_deg;
    s.lon_deg = g.lon_deg;
    s.h_m = g.h_m;
    s.cov_enu_m2 = Eigen::Matrix3d::Identity() * sigma_m * sigma_m;
    s.reference_count = 0;
    return s;
}

}  // namespace

ReplayRun replay_recording(const fs::path& dir, const drivers::replay::Manifest& manifest,
                           const ReplayOptions& options) {
    ReplayRun run;
    InProcessPeerBus bus;
    std::vector<Device> devices(manifest.devices.size());
    engine::EngineConfig config = options.engine;
    // The frame is a choice of coordinates, not information: the manifest's
    // origin makes the engine's ENU truth's ENU, so fixes score without a conversion.
    if (manifest.origin) {
        config.origin = engine::Geodetic{manifest.origin->lat_deg, manifest.origin->lon_deg, manifest.origin->h_m};
    }
    const auto window_ns = std::llround(config.wifi.position_window_s * 1e9);
    for (std::size_t i = 0; i < devices.size(); ++i) {
        drivers::replay::ReplayOptions source_options;
        source_options.fast = true;
        source_options.device = manifest.devices[i].id;
        source_options.max_records_per_wake = 1;
        devices[i].source = std::make_unique<drivers::replay::ReplaySource>(dir, source_options, devices[i].buffer);
        devices[i].engine = std::make_unique<engine::Engine>(config);
        devices[i].window_ns = window_ns;
        if (config.origin) {
            const engine::LocalFrame frame(*config.origin);
            for (const auto& ap : options.known_aps) {
                devices[i].engine->load_ap(stored_ap(ap, frame, options.known_ap_sigma_m));
            }
        }
        devices[i].peer_endpoint = bus.attach(*devices[i].engine);
        devices[i].source->start(hal::MonoTime{});
        run.devices.push_back(DeviceRun{});
        run.devices.back().id = manifest.devices[i].id;
    }
    align_devices(devices);

    // Min-heap of (merge time, device index): ties go to the earlier device.
    using Head = std::pair<std::int64_t, std::size_t>;
    std::priority_queue<Head, std::vector<Head>, std::greater<>> heads;
    auto push_head = [&](std::size_t i) {
        if (devices[i].fill()) {
            heads.emplace(measurement_mono_ns(devices[i].buffer.queue.front()) + devices[i].offset_ns, i);
        }
    };
    for (std::size_t i = 0; i < devices.size(); ++i) push_head(i);
    while (!heads.empty()) {
        const std::size_t i = heads.top().second;
        heads.pop();
        const hal::Measurement m = std::move(devices[i].buffer.queue.front());
        devices[i].buffer.queue.pop_front();
        record(m, devices[i], run.devices[i], options, bus);
        bus.deliver();
        push_head(i);
    }
    for (std::size_t i = 0; i < devices.size(); ++i) {
        run.devices[i].counters = devices[i].engine->counters();
        run.measurements += run.devices[i].measurements;
    }
    run.peer_published = bus.published();
    run.peer_delivered = bus.delivered();
    return run;
}

}  // namespace seampos::eval
