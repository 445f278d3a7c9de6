#include "tools/eval/eval_replay.hpp"

#include <deque>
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
    std::int64_t offset_ns = 0;  // added to device time to order devices against each other
    std::optional<hal::GnssSky> geometry;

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

void record(const hal::Measurement& m, Device& d, DeviceRun& run) {
    const std::int64_t t = measurement_mono_ns(m);
    if (!run.first_mono_ns) run.first_mono_ns = t;
    run.last_mono_ns = t;
    ++run.measurements;
    if (const auto* sky = std::get_if<hal::GnssSky>(&m)) {
        // The decoder emits an epoch's sky right after its fix.
        if (!run.fixes.empty() && run.fixes.back().fix.t_mono == sky->t_rx) {
            run.fixes.back().sky = *sky;
            if (has_geometry(*sky)) run.fixes.back().geometry = *sky;
        }
        if (has_geometry(*sky)) d.geometry = *sky;
    }
    auto fix = d.engine->on_measurement(m);
    if (!fix) return;
    FixRecord r;
    if (fix->t_utc) {
        r.t_utc_ns = hal::to_ns(*fix->t_utc);
    } else if (auto mapping = d.engine->clock_mapping(fix->device)) {
        r.t_utc_ns = hal::to_ns(mapping->to_utc(fix->t_mono));
    }
    r.geometry = d.geometry;
    r.fix = std::move(*fix);
    run.fixes.push_back(std::move(r));
}

}  // namespace

ReplayRun replay_recording(const fs::path& dir, const drivers::replay::Manifest& manifest) {
    ReplayRun run;
    InProcessPeerBus bus;
    std::vector<Device> devices(manifest.devices.size());
    engine::EngineConfig config;
    if (manifest.origin) {
        config.origin = engine::Geodetic{manifest.origin->lat_deg, manifest.origin->lon_deg, manifest.origin->h_m};
    }
    for (std::size_t i = 0; i < devices.size(); ++i) {
        drivers::replay::ReplayOptions options;
        options.fast = true;
        options.device = manifest.devices[i].id;
        options.max_records_per_wake = 1;
        devices[i].source = std::make_unique<drivers::replay::ReplaySource>(dir, options, devices[i].buffer);
        devices[i].engine = std::make_unique<engine::Engine>(config);
        devices[i].engine->set_peer_link(&bus.attach(*devices[i].engine));
        devices[i].source->start(hal::MonoTime{});
        run.devices.push_back(DeviceRun{manifest.devices[i].id, {}, {}, 0, {}, {}});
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
        record(m, devices[i], run.devices[i]);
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
