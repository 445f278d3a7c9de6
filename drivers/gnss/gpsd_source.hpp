// GNSS through a running gpsd, using libgps (TCP, JSON watch). The socket is
// made non-blocking and read whenever the loop sees it readable; each line is
// unpacked by libgps and converted by the pure functions of gpsd_decode.hpp.
// When gpsd goes away (EOF, error), the source closes, reports Lost, and
// reconnects with exponential backoff through wake_at(); Recovered follows.
// With a recorder tap, gpsd is also asked for the NMEA it reads, which is
// tapped as "gnss.nmea", so a recording made through gpsd replays like a tty.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "drivers/gnss/gpsd_decode.hpp"
#include "drivers/common/reconnect.hpp"
#include "drivers/common/reopening_source.hpp"
#include "drivers/registry.hpp"
#include "hal/source.hpp"

namespace seampos::drivers::gnss {

using namespace std::chrono_literals;

struct GpsdOptions {
    std::string host = "localhost";
    std::string port = "2947";
    std::string device = "gnss0";
    BackoffOptions backoff;
    GpsdDecodeOptions decode;
};

class GpsdSource final : public ReopeningSource {
public:
    // Does no I/O: the first on_wake() (due at once) connects.
    GpsdSource(GpsdOptions options, hal::MeasurementSink& sink, hal::RawTap* tap);
    ~GpsdSource() override;
    GpsdSource(const GpsdSource&) = delete;
    GpsdSource& operator=(const GpsdSource&) = delete;

    std::string name() const override;
    int fd() const override;
    void on_readable(hal::MonoTime now) override;
    hal::Counters counters() const override;
    bool is_open() const override { return connected_; }

private:
    // Connects and asks for the JSON watch.
    OpenResult open_device(hal::MonoTime now) override;
    void close_device() override;
    std::optional<hal::MonoTime> open_wake_at() const override;
    void on_open_wake(hal::MonoTime now) override;
    void handle_line(hal::MonoTime now, std::string_view line);
    void handle_tpv(hal::MonoTime now);
    std::string where() const { return options_.host + ":" + options_.port; }

    GpsdOptions options_;
    hal::RawTap* tap_;
    std::unique_ptr<gps_data_t> data_;  // large (skyview, AIS union): kept off the stack
    bool connected_ = false;
    bool more_lines_ = false;  // the per-call line budget ran out; continue at once
    std::optional<hal::GnssErrorStats> last_gst_;
    std::optional<hal::UtcTime> last_gst_time_;
    std::array<char, 8192> line_{};
    std::uint64_t lines_ = 0;
    std::uint64_t fixes_ = 0;
    std::uint64_t skies_ = 0;
    std::uint64_t gsts_ = 0;
    std::uint64_t nmea_lines_ = 0;
    std::uint64_t gpsd_errors_ = 0;
    std::uint64_t dropped_ = 0;  // TPV with mode 0, SKY without satellites, unknown classes
};

// Registry entry: driver "gpsd", options host (default localhost), port (2947),
// ep_errors ("true"/"false": use gpsd's epx/epy/epv as 1-sigma errors / 1.96).
extern const std::array<std::string_view, 3> kGpsdOptionKeys;
std::unique_ptr<hal::Source> make_gpsd_source(const DriverSpec& spec, hal::MeasurementSink& sink,
                                              hal::RawTap* tap);

}  // namespace seampos::drivers::gnss
