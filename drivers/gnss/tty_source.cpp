#include "drivers/gnss/tty_source.hpp"

#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <stdexcept>

namespace seampos::drivers::gnss {

namespace {

struct BaudRow {
    int baud;
    speed_t speed;
};
constexpr std::array<BaudRow, 9> kBauds{{{4800, B4800}, {9600, B9600}, {19200, B19200},
                                         {38400, B38400}, {57600, B57600}, {115200, B115200},
                                         {230400, B230400}, {460800, B460800}, {921600, B921600}}};
constexpr std::array<int, 9> kBaudValues{4800, 9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600};

std::optional<speed_t> speed_for(int baud) {
    for (const auto& row : kBauds) {
        if (row.baud == baud) return row.speed;
    }
    return std::nullopt;
}

// Raw 8N1, no flow control, no echo, no line editing: the bytes exactly as sent.
// A non-tty (named pipe, socket) is read as it is, so ENOTTY is not an error.
std::string configure(int fd, speed_t speed) {
    termios tio{};
    if (::tcgetattr(fd, &tio) != 0) {
        return errno == ENOTTY ? std::string() : std::string("tcgetattr: ") + std::strerror(errno);
    }
    ::cfmakeraw(&tio);
    tio.c_cflag |= CLOCAL | CREAD;
    tio.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS | CSTOPB);
    tio.c_cc[VMIN] = 1;
    tio.c_cc[VTIME] = 0;
    if (::cfsetispeed(&tio, speed) != 0 || ::cfsetospeed(&tio, speed) != 0) {
        return std::string("cfsetspeed: ") + std::strerror(errno);
    }
    if (::tcsetattr(fd, TCSANOW, &tio) != 0) return std::string("tcsetattr: ") + std::strerror(errno);
    return {};
}

}  // namespace

std::span<const int> supported_bauds() { return kBaudValues; }
bool is_supported_baud(int baud) { return speed_for(baud).has_value(); }

TtySource::TtySource(TtyOptions options, hal::MeasurementSink& sink, hal::RawTap* tap)
    : ReopeningSource(options.backoff, sink),
      options_(std::move(options)),
      tap_(tap),
      decoder_(options_.device, sink, options_.nmea) {
    if (options_.path.empty()) throw std::invalid_argument("nmea-tty: the device path is empty");
    if (!is_supported_baud(options_.baud)) {
        throw std::invalid_argument("nmea-tty: unsupported baud rate " + std::to_string(options_.baud) +
                                    " (use 4800, 9600, 19200, 38400, 57600, 115200, 230400, 460800 or 921600)");
    }
}

TtySource::~TtySource() { close_device(); }

std::string TtySource::name() const { return "nmea-tty:" + options_.device; }

ReopeningSource::OpenResult TtySource::open_device(hal::MonoTime) {
    UniqueFd fd(::open(options_.path.c_str(), O_RDONLY | O_NOCTTY | O_NONBLOCK | O_CLOEXEC));
    if (!fd) return OpenResult::failed(options_.path + ": " + std::strerror(errno));
    if (std::string err = configure(fd.get(), *speed_for(options_.baud)); !err.empty()) {
        return OpenResult::failed(options_.path + ": " + err);
    }
    fd_ = std::move(fd);
    return OpenResult::ok(options_.path);
}

void TtySource::hang_up(hal::MonoTime now, const std::string& why) {
    decoder_.reset_framing();
    decoder_.flush(now);
    last_rx_.reset();
    lose(now, options_.path + ": " + why);
}

void TtySource::on_readable(hal::MonoTime now) {
    if (!fd_) return;
    std::array<char, 4096> buf{};
    // Bounded so one chatty device cannot starve the loop; level-triggered polling resumes it.
    for (int i = 0; i < 16; ++i) {
        const ssize_t n = ::read(fd_.get(), buf.data(), buf.size());
        if (n > 0) {
            bytes_ += static_cast<std::uint64_t>(n);
            last_rx_ = now;
            decoder_.push_bytes(std::span<const char>(buf.data(), static_cast<std::size_t>(n)), now, tap_);
            continue;
        }
        if (n == 0) return hang_up(now, "end of file (hang-up)");
        if (errno == EINTR) continue;
        if (errno == EAGAIN || errno == EWOULDBLOCK) return;
        return hang_up(now, std::strerror(errno));
    }
}

std::optional<hal::MonoTime> TtySource::open_wake_at() const {
    if (last_rx_) return *last_rx_ + kTtySilenceFlush;
    return std::nullopt;
}

void TtySource::on_open_wake(hal::MonoTime now) {
    if (last_rx_ && now - *last_rx_ >= kTtySilenceFlush) {
        ++silence_flushes_;
        decoder_.flush(now);
        last_rx_.reset();
    }
}

hal::Counters TtySource::counters() const {
    hal::Counters out{
        {"opens", reconnect().successes(), "the device was opened (the first time and after each loss)"},
        {"open_failures", reconnect().failures(), "an open failed; retried with backoff"},
        {"losses", reconnect().losses(),
         "an open device went away (read error, hang-up, removal); reopened with backoff"},
        {"bytes", bytes_, "bytes read from the device"},
        {"silence_flushes", silence_flushes_,
         "an epoch was closed because the receiver went quiet after it"}};
    for (auto& c : decoder_.counter_list()) out.push_back(std::move(c));
    return out;
}

const std::array<std::string_view, 2> kTtyOptionKeys{"path", "baud"};

namespace {

int parse_baud(const std::string& v) {
    int b = 0;
    const auto r = std::from_chars(v.data(), v.data() + v.size(), b);
    if (r.ec != std::errc{} || r.ptr != v.data() + v.size() || !is_supported_baud(b)) {
        throw DriverOptionError("baud", "driver nmea-tty: baud \"" + v +
                                            "\" is not one of 4800, 9600, 19200, 38400, "
                                            "57600, 115200, 230400, 460800, 921600");
    }
    return b;
}

}  // namespace

std::unique_ptr<hal::Source> make_tty_source(const DriverSpec& spec, hal::MeasurementSink& sink,
                                             hal::RawTap* tap) {
    TtyOptions o;
    auto path = spec.options.find("path");
    if (path == spec.options.end() || path->second.empty()) {
        throw DriverOptionError("path", "driver nmea-tty: \"path\" is required (e.g. /dev/ttyACM0)");
    }
    o.path = path->second;
    if (auto baud = spec.options.find("baud"); baud != spec.options.end()) o.baud = parse_baud(baud->second);
    if (!spec.device.empty()) o.device = spec.device;
    return std::make_unique<TtySource>(std::move(o), sink, tap);
}

}  // namespace seampos::drivers::gnss
