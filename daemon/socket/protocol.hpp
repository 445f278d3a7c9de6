// gpsd-compatible JSON protocol: request framing and parsing (pure, no I/O)
// and the encoders of every object seamposd sends. Both the daemon and the
// `seampos` client tool use it, so the two cannot drift apart.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "engine/core/fix.hpp"
#include "engine/time/clock_mapper.hpp"
#include "hal/counter_list.hpp"
#include "hal/source.hpp"
#include "hal/time.hpp"

namespace seampos::daemon::protocol {

inline constexpr std::string_view kRelease = "seampos 0.1.0";
// gpsd 3.x numbers; clients must key on "class" and fields, not on these.
inline constexpr int kProtoMajor = 3;
inline constexpr int kProtoMinor = 14;
inline constexpr std::size_t kMaxRequestBytes = 8 * 1024;

// ---- requests -------------------------------------------------------------

enum class Command : std::uint8_t { Watch, Poll, Devices, Version, Status, ApMap };

// ?WATCH= attributes. Empty means "not given": the client's current setting stays.
struct WatchParams {
    std::optional<bool> enable;
    std::optional<bool> json;
    std::optional<bool> nmea;
    std::optional<int> raw;
    std::optional<bool> scaled;
    std::optional<bool> timing;
    std::optional<bool> split24;
    std::optional<bool> pps;
    std::optional<bool> apmap;  // seampos: stream APMAP when the map changes
    std::optional<std::string> device;
};

struct Request {
    Command command = Command::Version;
    WatchParams watch;  // only for Command::Watch
};

struct RequestError {
    std::string message;  // sent back verbatim in an ERROR object
};

using ParseResult = std::variant<Request, RequestError>;

// One request as framed by RequestFramer, e.g. `?WATCH={"enable":true}` (the
// trailing ';' optional). Never throws.
ParseResult parse_request(std::string_view text);

// Splits a client's byte stream into requests. gpsd clients terminate a
// request with ';', a newline, or both; a ';' inside a JSON string does not
// end it. Bounded: a request longer than max_bytes is an overflow.
class RequestFramer {
public:
    explicit RequestFramer(std::size_t max_bytes = kMaxRequestBytes) : max_bytes_(max_bytes) {}

    // Feeds bytes; returns the complete requests they finish (blank ones skipped).
    // After an overflow the framer stays overflowed and returns nothing more.
    std::vector<std::string> push(std::string_view bytes);
    bool overflowed() const { return overflowed_; }
    std::size_t pending_bytes() const { return current_.size(); }

private:
    void finish(std::vector<std::string>& out);

    std::size_t max_bytes_;
    std::string current_;
    bool in_string_ = false;
    bool escaped_ = false;
    bool overflowed_ = false;
};

// ---- objects sent ---------------------------------------------------------

// The state a client's WATCH echoes back.
struct WatchState {
    bool enable = false;
    bool json = false;
    bool nmea = false;
    int raw = 0;
    bool scaled = false;
    bool timing = false;
    bool split24 = false;
    bool pps = false;
    bool apmap = false;  // echoed only when true, so gpsd-only clients see gpsd's WATCH
    std::optional<std::string> device;
};
void apply_watch(WatchState& state, const WatchParams& params);

struct DeviceInfo {
    std::string path;    // device id (TPV.device names the same string)
    std::string driver;  // registry driver name, e.g. "nmea-tty" or "replay"
    std::optional<hal::UtcTime> activated;
};

struct SourceStatus {
    std::string name;
    bool fd_open = false;
    bool finished = false;
    hal::Counters counters;
};

struct ClientCounters {
    std::uint64_t connected = 0;        // clients connected now
    std::uint64_t accepted = 0;         // since start
    std::uint64_t dropped_stalled = 0;  // no progress or queue overflow
    std::uint64_t dropped_garbage = 0;  // repeated bad or oversize requests
    std::uint64_t bad_requests = 0;
};

// One device's clock mapping (engine/time), as CLOCK and STATUS publish it.
struct ClockStatus {
    std::string device;
    std::optional<engine::ClockMapping> mapping;  // empty: no mapping yet
    engine::ClockCounters counters;
};

// A fix as published, with what the daemon knows beside the engine's Fix.
struct PublishedFix {
    engine::Fix fix;
    std::optional<double> ept_s;  // TPV "ept": 95% time error, seconds
};

// gpsd's TOFF and PPS objects share this layout: a UTC time ("real") paired
// with the device clock's reading at the same instant ("clock"). seampos's
// clock is the device's CLOCK_MONOTONIC (what the engine maps), not
// CLOCK_REALTIME as in gpsd: see docs/socket-api.md.
struct TimePair {
    std::string device;
    hal::UtcTime real;
    hal::MonoTime clock;
    int precision = 0;  // NTP precision: log2 of the 1-sigma uncertainty in seconds
};

// The AP map's store as STATUS shows it (daemon/apmap/ap_map_sync.hpp).
struct ApMapStatus {
    std::string file;      // empty when off
    std::string state;     // off, open, refused, failed
    std::string last_error;
    std::size_t entries = 0;
    std::uint64_t last_revision = 0;
    std::vector<std::pair<std::string, std::uint64_t>> counters;
};

using CounterValues = std::vector<std::pair<std::string, std::uint64_t>>;

// Appends every counter of a module's own list (hal/counter_list.hpp), by its name.
inline void append_counters(CounterValues& out, const hal::CounterList& list) {
    for (const hal::CounterInfo& c : list) out.emplace_back(std::string(c.name), c.value);
}

struct StatusSnapshot {
    double uptime_s = 0.0;
    std::vector<ClockStatus> clocks;  // counters: engine::list_counters(ClockCounters)
    std::vector<SourceStatus> sources;
    CounterValues engine;             // engine::list_counters(EngineCounters), then the daemon's own
    ClientCounters clients;
    std::vector<std::string> listeners;  // "unix:/run/seampos/seampos.sock", "tcp:127.0.0.1:2947"
    CounterValues wifi;               // engine::list_counters(WifiCounters)
    CounterValues ftm;                // engine::list_counters(FtmCounters)
    std::optional<ApMapStatus> ap_map;
};

// Each encoder returns one line terminated by "\r\n", as gpsd sends.
std::string encode_version();
std::string encode_devices(const std::vector<DeviceInfo>& devices);
std::string encode_watch(const WatchState& state);
std::string encode_tpv(const engine::Fix& fix, std::optional<double> ept_s = std::nullopt);
// POLL with the latest fix per device (gpsd's layout: "tpv", "gst", "sky" arrays)
// and seampos's "clock" array: the CLOCK object of every mapped device.
std::string encode_poll(std::optional<hal::UtcTime> now, const std::vector<PublishedFix>& latest,
                        const std::vector<ClockStatus>& clocks, std::size_t active_devices);
std::string encode_toff(const TimePair& toff);  // NMEA time of an epoch / its receive time
std::string encode_pps(const TimePair& pps);    // a PPS edge's UTC second / its assert time
// CLOCK (seampos): the mapping of the device's monotonic clock to UTC.
std::string encode_clock(const std::string& device, const engine::ClockMapping& mapping);

// NTP precision (gpsd's TOFF/PPS "precision") of a 1-sigma uncertainty:
// ceil(log2(sigma_s)), clamped to [-30, 0]; -30 for zero or non-finite input.
int ntp_precision(double sigma_s);
// TPV "ept" of a mapping at a device time: 95% (1.96 sigma) in seconds.
double ept_seconds(const engine::ClockMapping& mapping, hal::MonoTime t);
std::string encode_status(const StatusSnapshot& status);
std::string encode_error(std::string_view message);

// ISO-8601 UTC with milliseconds and "Z", e.g. "2024-05-01T12:00:00.250Z".
std::string format_utc(hal::UtcTime t);

}  // namespace seampos::daemon::protocol
