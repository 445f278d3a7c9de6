// A recording folder as a source: the device's gnss.nmea lines go through the same
// NmeaStreamDecoder a live tty uses, pps.csv rows become PpsEdge, wifi.pcap
// frames go through the same decode_monitor_frame a live monitor interface uses
// (the pcap record time is the device's CLOCK_MONOTONIC receive time), and
// ftm.pcap nl80211 peer-measurement results go through the same parser the live
// wifi-ftm source uses (nl80211::read_ftm_pcap) and become WifiRange.
// Measurements carry the RECORDED times; only the pacing follows the real
// monotonic clock.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "drivers/gnss/nmea_stream.hpp"
#include "drivers/replay/recording.hpp"
#include "drivers/wifi/monitor_frame.hpp"
#include "drivers/wifi/nl80211_pcap.hpp"
#include "drivers/wifi/pcap_file.hpp"
#include "hal/source.hpp"

namespace seampos::drivers::replay {

struct ReplayOptions {
    double rate = 1.0;  // recorded seconds per real second (2.0 = twice as fast)
    bool fast = false;  // ignore recorded pace; emit as fast as the loop allows
    std::string device;  // empty = first device in the manifest
    std::size_t max_records_per_wake = 64;  // bounds one on_wake so the loop keeps serving clients
};

// The device's beacon capture in a recording (docs/recording-format.md, docs/wifi.md).
inline constexpr std::string_view kWifiPcapFile = "wifi.pcap";
// The device's FTM results (docs/recording-format.md, docs/nl80211.md).
inline constexpr std::string_view kFtmPcapFile = "ftm.pcap";

// Same as the live driver: an epoch still open after this much silence is emitted.
inline constexpr hal::Duration kNmeaSilenceFlush = std::chrono::milliseconds(1500);

class ReplaySource final : public hal::Source {
public:
    // Reads the manifest and the device's files. Throws RecordingError with a clear message.
    ReplaySource(std::filesystem::path dir, ReplayOptions options, hal::MeasurementSink& sink);

    // Nothing is emitted before start(); the first recorded time maps to `now`.
    void start(hal::MonoTime now);
    // Backpressure from the daemon (--fast): while paused nothing is emitted.
    void set_paused(bool paused);
    const Manifest& manifest() const { return manifest_; }
    const std::string& device() const { return device_; }
    // Bad lines met while loading (also logged as warnings).
    const std::vector<BadLine>& bad_lines() const { return report_.bad_lines; }

    std::string name() const override;
    int fd() const override { return -1; }
    void on_readable(hal::MonoTime) override {}
    std::optional<hal::MonoTime> wake_at() const override;
    void on_wake(hal::MonoTime now) override;
    // True once everything, then the Finished event, has been emitted.
    bool finished() const override { return finished_; }
    hal::Counters counters() const override;

private:
    // One timeline entry: an NMEA line (index into nmea_.records), a PPS edge, a
    // wifi.pcap record or an FTM range (one successful peer of an ftm.pcap result).
    enum class Stream : std::uint8_t { Nmea, Pps, Wifi, Ftm };
    struct Item {
        hal::MonoTime t;
        Stream stream = Stream::Nmea;
        std::size_t index = 0;
    };
    void build_timeline();
    hal::MonoTime due_time(hal::MonoTime recorded) const;
    void emit(const Item& item);
    void emit_nmea(const NmeaRecord& rec);
    void finish();

    std::filesystem::path dir_;
    ReplayOptions options_;
    hal::MeasurementSink& sink_;
    Manifest manifest_;
    std::string device_;
    NmeaFile nmea_;
    std::vector<hal::PpsEdge> pps_;
    std::vector<wifi::PcapRecord> wifi_;
    bool has_wifi_ = false;
    bool wifi_truncated_tail_ = false;  // wifi.pcap ends inside a record (a writer killed mid-record)
    wifi::FrameCounters wifi_counters_;
    std::vector<hal::WifiRange> ftm_;
    bool has_ftm_ = false;
    wifi::nl80211::FtmPcapCounters ftm_counters_;
    std::uint64_t ftm_ranges_emitted_ = 0;
    ReadReport report_;  // nmea and pps files together
    std::vector<Item> timeline_;
    std::optional<gnss::NmeaStreamDecoder> decoder_;
    std::size_t next_ = 0;
    std::optional<hal::MonoTime> start_real_;
    std::optional<hal::MonoTime> last_nmea_t_;  // recorded time of the last line pushed
    std::optional<hal::MonoTime> last_wake_;
    bool paused_ = false;
    bool finished_ = false;
    std::uint64_t pps_edges_ = 0;
};

}  // namespace seampos::drivers::replay
