// A GNSS receiver on a serial tty (or USB CDC/ACM, or a pty): opened non-blocking in
// raw mode, read into NmeaStreamDecoder. A vanished device (EOF, EIO, hang-up) is
// closed, reported Lost, and reopened with exponential backoff; Recovered follows.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "drivers/gnss/nmea_stream.hpp"
#include "drivers/common/reopening_source.hpp"
#include "drivers/common/unique_fd.hpp"
#include "drivers/registry.hpp"
#include "hal/source.hpp"

namespace seampos::drivers::gnss {

using namespace std::chrono_literals;

struct TtyOptions {
    std::string path;
    int baud = 9600;
    std::string device = "gnss0";
    BackoffOptions backoff;
    NmeaStreamOptions nmea;
};

// An epoch still being assembled is emitted after this much silence on the line.
inline constexpr hal::Duration kTtySilenceFlush = 1500ms;

// The baud rates a tty can be set to here (4800..921600).
std::span<const int> supported_bauds();
bool is_supported_baud(int baud);

class TtySource final : public ReopeningSource {
public:
    // Does no I/O: the first on_wake() (wake_at() is due at once) opens the device.
    // Throws std::invalid_argument for an unsupported baud rate or an empty path.
    TtySource(TtyOptions options, hal::MeasurementSink& sink, hal::RawTap* tap);
    ~TtySource() override;
    TtySource(const TtySource&) = delete;
    TtySource& operator=(const TtySource&) = delete;

    std::string name() const override;
    int fd() const override { return fd_.get(); }
    void on_readable(hal::MonoTime now) override;
    hal::Counters counters() const override;
    bool is_open() const override { return static_cast<bool>(fd_); }

private:
    OpenResult open_device(hal::MonoTime now) override;
    void close_device() override { fd_.reset(); }
    std::optional<hal::MonoTime> open_wake_at() const override;
    void on_open_wake(hal::MonoTime now) override;
    // The line hung up or failed: the epoch being assembled is flushed first.
    void hang_up(hal::MonoTime now, const std::string& why);

    TtyOptions options_;
    hal::RawTap* tap_;
    NmeaStreamDecoder decoder_;
    UniqueFd fd_;
    std::optional<hal::MonoTime> last_rx_;  // bytes since the last flush, at this time
    std::uint64_t bytes_ = 0;
    std::uint64_t silence_flushes_ = 0;
};

// Registry entry: driver "nmea-tty", options path (required, e.g. /dev/ttyACM0) and
// baud (one of supported_bauds(), default 9600).
extern const std::array<std::string_view, 2> kTtyOptionKeys;
std::unique_ptr<hal::Source> make_tty_source(const DriverSpec& spec, hal::MeasurementSink& sink,
                                             hal::RawTap* tap);

}  // namespace seampos::drivers::gnss
