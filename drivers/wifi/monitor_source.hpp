// The live WiFi capture source: beacons from a monitor interface through an
// AF_PACKET socket, stamped by the kernel on receipt.
//
// Setup (first wake-up, retried with backoff like every device driver):
//  - create = true: find the phy (option `phy`, else the first one that supports
//    monitor mode), create the monitor interface `interface` through nl80211
//    (or reuse one of that name that is already a monitor);
//  - create = false: use `interface` as it is; without a channel plan nl80211 is
//    not touched at all (the TAP integration test and interfaces set up by iw);
//  - bring the interface up (SIOCSIFFLAGS) if it is down;
//  - set the first channel of the plan; with several, hop every `dwell`;
//  - open AF_PACKET/SOCK_RAW with a classic-BPF filter that passes beacons only,
//    attached before the socket is bound so no unfiltered frame slips in, and
//    SO_TIMESTAMPNS receive times.
// Clock domains: the kernel's receive time is CLOCK_REALTIME; each read batch
// maps it to CLOCK_MONOTONIC with one clock-pair sample
// (drivers/common/clock_pair.hpp).
// Teardown deletes the interface only if this source created it, and puts an
// existing interface back down only if this source brought it up.
#pragma once

#include <linux/filter.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "drivers/common/reconnect.hpp"
#include "drivers/common/reopening_source.hpp"
#include "drivers/common/unique_fd.hpp"
#include "drivers/registry.hpp"
#include "drivers/wifi/monitor_frame.hpp"
#include "drivers/wifi/nl80211_msg.hpp"
#include "hal/source.hpp"

namespace seampos::drivers::wifi {

namespace nl80211 {
class Socket;
}

using namespace std::chrono_literals;

// ---- pure parts ----

// Classic BPF: radiotap length (little-endian u16 at offset 2, loaded byte by
// byte because BPF loads are big-endian), then the 802.11 frame control byte at
// that offset must be 0x80 (version 0, management, subtype 8 = beacon). Passes
// up to snaplen bytes; a frame too short for either load is dropped by the
// kernel's out-of-bounds rule.
std::vector<sock_filter> beacon_filter(std::uint32_t snaplen = 65535);

// "1,6,11" (channel numbers) or "2412,2437" (MHz: any value >= 1000) into
// channels of width 20 MHz (no HT). Throws std::invalid_argument naming the bad item.
std::vector<nl80211::Channel> parse_channel_list(const std::string& text);

// ---- the source ----

struct MonitorOptions {
    std::string device = "wifi0";        // id in measurements and recordings
    std::string interface = "seamon0";   // the monitor interface (created or existing)
    std::optional<std::string> phy;      // "phy0" or "0"; create only
    bool create = false;
    std::vector<nl80211::Channel> channels;  // empty: leave the channel alone; >1: hop plan
    hal::Duration dwell = 200ms;             // per channel when hopping
    std::size_t max_frames_per_read = 64;    // bounded work per readable event
    int rcvbuf_bytes = 1 << 20;
    BackoffOptions backoff;
};

class MonitorSource final : public ReopeningSource {
public:
    MonitorSource(MonitorOptions options, hal::MeasurementSink& sink, hal::RawTap* tap);
    ~MonitorSource() override;
    MonitorSource(const MonitorSource&) = delete;
    MonitorSource& operator=(const MonitorSource&) = delete;

    std::string name() const override;
    int fd() const override { return fd_.get(); }
    void on_readable(hal::MonoTime now) override;
    hal::Counters counters() const override;

    const FrameCounters& frame_counters() const { return frames_; }
    bool is_open() const override { return static_cast<bool>(fd_); }

private:
    OpenResult open_device(hal::MonoTime now) override;
    // Closes the socket only; the interface stays as set up until teardown().
    void close_device() override;
    void on_opened(hal::MonoTime now) override;
    std::optional<hal::MonoTime> open_wake_at() const override { return next_hop_at_; }
    void on_open_wake(hal::MonoTime now) override;
    void setup_interface();
    void open_socket();
    void hop(hal::MonoTime now);
    void teardown();
    bool read_one(std::int64_t realtime_minus_mono_ns, std::vector<std::uint8_t>& buf);

    MonitorOptions options_;
    hal::RawTap* tap_;
    std::unique_ptr<nl80211::Socket> nl_;  // only when nl80211 is needed
    UniqueFd fd_;
    unsigned ifindex_ = 0;
    bool created_ = false;
    bool brought_up_ = false;
    std::size_t channel_index_ = 0;
    std::optional<hal::MonoTime> next_hop_at_;
    FrameCounters frames_;
    std::uint64_t read_errors_ = 0;
    std::uint64_t no_timestamp_ = 0;
    std::uint64_t hops_ = 0;
    std::uint64_t hop_errors_ = 0;
    std::uint64_t kernel_drops_ = 0;
};

// Registry entry "wifi-monitor": options interface, phy, create (true/false),
// channel or freq (one, or a comma list = hop plan), dwell_ms.
extern const std::array<std::string_view, 6> kMonitorOptionKeys;
std::unique_ptr<hal::Source> make_monitor_source(const DriverSpec& spec, hal::MeasurementSink& sink,
                                                 hal::RawTap* tap);

}  // namespace seampos::drivers::wifi
