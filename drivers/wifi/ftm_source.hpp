// The live FTM ranging source "wifi-ftm": every `interval` it asks the kernel
// (nl80211 NL80211_CMD_PEER_MEASUREMENT_START, one request with every target as
// a peer) for an 802.11mc FTM session and emits each peer result as a
// hal::WifiRange. The kernel sends the results (PEER_MEASUREMENT_RESULT, one
// per peer) and the end (PEER_MEASUREMENT_COMPLETE) by unicast to the socket
// that started the session (net/wireless/pmsr.c), so one genl socket carries
// both the request and the results.
//
// Never fatal: a refused request (-EBUSY, -EOPNOTSUPP, ...) is counted and the
// next interval tries again; a session that has not completed `timeout` after
// its start is counted as timed out and forgotten (late results are still
// emitted, counted as stale); a socket that cannot be opened is retried with
// the shared backoff (drivers/common/reconnect.hpp).
//
// The I/O sits behind FtmTransport so the scheduling and request/result logic
// runs in tests with a fake transport and libnl message buffers; the real
// transport is the nl80211 Socket of nl80211_socket.hpp.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/common/reconnect.hpp"
#include "drivers/common/reopening_source.hpp"
#include "drivers/registry.hpp"
#include "drivers/wifi/nl80211_msg.hpp"
#include "hal/source.hpp"

namespace seampos::drivers::wifi {

using namespace std::chrono_literals;

// ---- the transport ----

class FtmTransport {
public:
    virtual ~FtmTransport() = default;
    virtual int family() const = 0;
    virtual int fd() const = 0;  // to poll for results; -1 for a fake
    // The controller's NEWFAMILY reply for nl80211 (first record of ftm.pcap).
    virtual std::vector<std::uint8_t> family_announcement() const = 0;
    // Sends one PEER_MEASUREMENT_START. The cookie the kernel answered, or the
    // negative errno it refused the request with.
    struct StartReply {
        int error = 0;
        std::uint64_t cookie = 0;
    };
    virtual StartReply start(nl80211::NlMsg request) = 0;
    // Every message that has arrived since the last call (non-blocking).
    virtual void receive(const std::function<void(nl_msg*)>& on_message) = 0;
};

// The kernel transport: one nl80211 Socket, non-blocking, sequence checks off
// (results carry sequence 0). Throws nl80211::Nl80211Error when nl80211 is absent.
std::unique_ptr<FtmTransport> make_nl80211_ftm_transport();

// ---- pure parts ----

// "02:00:00:00:01:01@5180,02:00:00:00:01:02@2437" (BSSID @ control frequency in
// MHz, or @ channel number below 1000). Throws std::invalid_argument naming the item.
std::vector<nl80211::FtmPeer> parse_ftm_targets(const std::string& text);

// ---- the source ----

struct FtmOptions {
    std::string device = "wifi0";       // id in measurements and recordings
    std::string interface = "wlan0";    // the station interface that initiates FTM
    std::vector<nl80211::FtmPeer> targets;
    hal::Duration interval = 1s;
    hal::Duration timeout = 2s;         // a session not complete by then is abandoned
    BackoffOptions backoff;
};

struct FtmCounters {
    std::uint64_t requests = 0;        // START messages accepted by the kernel
    std::uint64_t request_errors = 0;  // START refused (errno) or no interface
    std::uint64_t results = 0;         // PEER_MEASUREMENT_RESULT messages parsed
    std::uint64_t ranges = 0;          // successful peers emitted as WifiRange
    std::uint64_t failed_peers = 0;    // peers with a failure status or no RTT/distance
    std::uint64_t completions = 0;     // PEER_MEASUREMENT_COMPLETE of our session
    std::uint64_t timeouts = 0;        // sessions abandoned after `timeout`
    std::uint64_t stale_results = 0;   // results of a session no longer awaited (still emitted)
    std::uint64_t bad_messages = 0;    // messages that are neither (other events, malformed)
    std::uint64_t skipped_intervals = 0;  // an interval came while a session was still running
};

class FtmSource final : public ReopeningSource {
public:
    using TransportFactory = std::function<std::unique_ptr<FtmTransport>()>;
    // Resolves `interface` to an ifindex at open (if_nametoindex), unless
    // `ifindex` is given (tests). Throws std::invalid_argument without targets.
    FtmSource(FtmOptions options, hal::MeasurementSink& sink, hal::RawTap* tap,
              TransportFactory factory = make_nl80211_ftm_transport,
              std::optional<std::uint32_t> ifindex = std::nullopt);

    std::string name() const override;
    int fd() const override { return transport_ ? transport_->fd() : -1; }
    void on_readable(hal::MonoTime now) override;
    hal::Counters counters() const override;

    const FtmCounters& ftm_counters() const { return counters_; }
    bool is_open() const override { return transport_ != nullptr; }
    // The request the source sends each interval (for tests and docs).
    nl80211::FtmRequest request() const;

private:
    struct Session {
        std::uint64_t cookie = 0;
        hal::MonoTime deadline;
    };
    OpenResult open_device(hal::MonoTime now) override;
    void close_device() override { transport_.reset(); }
    // Taps the family announcement and starts the first session at once.
    void on_opened(hal::MonoTime now) override;
    std::optional<hal::MonoTime> open_wake_at() const override;
    void on_open_wake(hal::MonoTime now) override;
    void start_session(hal::MonoTime now);
    void handle(nl_msg* msg, hal::MonoTime now);
    void handle_result(nl_msg* msg, const nl80211::PmsrResult& result, hal::MonoTime now);
    void tap(hal::MonoTime t, std::span<const std::uint8_t> bytes);

    FtmOptions options_;
    hal::RawTap* tap_;
    TransportFactory factory_;
    std::optional<std::uint32_t> ifindex_;
    std::unique_ptr<FtmTransport> transport_;
    std::optional<hal::MonoTime> next_start_;
    std::optional<Session> session_;
    FtmCounters counters_;
};

// Registry entry "wifi-ftm": options interface, targets (see parse_ftm_targets),
// interval_s (default 1), timeout_s (default 2).
extern const std::array<std::string_view, 4> kFtmOptionKeys;
std::unique_ptr<hal::Source> make_ftm_source(const DriverSpec& spec, hal::MeasurementSink& sink,
                                             hal::RawTap* tap);

}  // namespace seampos::drivers::wifi
