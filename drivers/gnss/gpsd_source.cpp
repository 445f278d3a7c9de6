#include "drivers/gnss/gpsd_source.hpp"

#include <fcntl.h>
#include <spdlog/spdlog.h>

#include <cerrno>
#include <charconv>
#include <cstring>

namespace seampos::drivers::gnss {

namespace {

// Lines handled per on_readable(); the rest wait for an immediate wake-up so one
// burst cannot starve the other sources of the loop.
constexpr int kLinesPerCall = 256;
constexpr std::string_view kNmeaStream = "gnss.nmea";

}  // namespace

GpsdSource::GpsdSource(GpsdOptions options, hal::MeasurementSink& sink, hal::RawTap* tap)
    : ReopeningSource(options.backoff, sink),
      options_(std::move(options)),
      tap_(tap),
      data_(std::make_unique<gps_data_t>()) {
    if (options_.host.empty()) throw std::invalid_argument("gpsd: the host is empty");
}

GpsdSource::~GpsdSource() { close_device(); }

std::string GpsdSource::name() const { return "gpsd:" + options_.device; }

int GpsdSource::fd() const { return connected_ ? data_->gps_fd : -1; }

void GpsdSource::close_device() {
    if (connected_) ::gps_close(data_.get());
    connected_ = false;
    more_lines_ = false;
}

ReopeningSource::OpenResult GpsdSource::open_device(hal::MonoTime) {
    *data_ = gps_data_t{};
    // gps_open connects synchronously; on loopback (the usual gpsd) that is immediate.
    if (::gps_open(options_.host.c_str(), options_.port.c_str(), data_.get()) != 0) {
        return OpenResult::failed("gpsd " + where() + ": " + ::gps_errstr(errno));
    }
    connected_ = true;
    unsigned flags = WATCH_ENABLE | WATCH_JSON;
    if (tap_ != nullptr) flags |= WATCH_NMEA;
    const int fl = ::fcntl(data_->gps_fd, F_GETFL);
    if (::gps_stream(data_.get(), flags, nullptr) != 0 || fl < 0 ||
        ::fcntl(data_->gps_fd, F_SETFL, fl | O_NONBLOCK) != 0) {
        return OpenResult::failed("gpsd " + where() + ": watch request failed: " + std::strerror(errno));
    }
    last_gst_.reset();
    last_gst_time_.reset();
    return OpenResult::ok("gpsd " + where());
}

void GpsdSource::on_readable(hal::MonoTime now) {
    more_lines_ = false;
    for (int i = 0; i < kLinesPerCall && connected_; ++i) {
        errno = 0;
        const int n = ::gps_read(data_.get(), line_.data(), static_cast<int>(line_.size()));
        if (n > 0) {
            handle_line(now, std::string_view(line_.data(), ::strnlen(line_.data(), line_.size())));
            continue;
        }
        // 0: no complete line buffered. -1 with EAGAIN: the same, from an older libgps.
        if (n == 0 || errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return;
        return lose(now, "gpsd " + where() + ": " + (errno != 0 ? std::strerror(errno) : "connection closed by gpsd"));
    }
    more_lines_ = connected_;
}

void GpsdSource::handle_line(hal::MonoTime now, std::string_view line) {
    ++lines_;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    switch (classify_gpsd_line(line)) {
        case GpsdClass::Tpv: return handle_tpv(now);
        case GpsdClass::Sky:
            if (auto sky = decode_sky(*data_, options_.device, now)) {
                ++skies_;
                sink().on_measurement(std::move(*sky));
            } else {
                ++dropped_;
            }
            return;
        case GpsdClass::Gst:
            ++gsts_;
            last_gst_ = decode_gst(*data_);
            last_gst_time_ = utc_from_timespec(data_->gst.utctime);
            return;
        case GpsdClass::Nmea:
            ++nmea_lines_;
            if (tap_ != nullptr) tap_->on_raw(options_.device, kNmeaStream, now, line);
            return;
        case GpsdClass::Error:
            ++gpsd_errors_;
            spdlog::warn("{}: gpsd reports an error: {}", name(), line);
            return;
        case GpsdClass::Version:
        case GpsdClass::Devices:
        case GpsdClass::Watch: return;
        case GpsdClass::Other: ++dropped_; return;
    }
}

void GpsdSource::handle_tpv(hal::MonoTime now) {
    const auto t_fix = utc_from_timespec(data_->fix.time);
    const bool gst_ok = last_gst_ && gst_matches_fix(last_gst_time_, t_fix);
    auto fix = decode_tpv(*data_, options_.device, now, gst_ok ? last_gst_ : std::nullopt,
                          options_.decode);
    if (!fix) {
        ++dropped_;
        return;
    }
    ++fixes_;
    sink().on_measurement(std::move(*fix));
}

std::optional<hal::MonoTime> GpsdSource::open_wake_at() const {
    if (more_lines_) return hal::MonoTime{};  // at once
    return std::nullopt;
}

void GpsdSource::on_open_wake(hal::MonoTime now) {
    if (more_lines_) on_readable(now);
}

hal::Counters GpsdSource::counters() const {
    return {{"connects", reconnect().successes(),
             "the connection to gpsd was made (the first time and after each loss)"},
            {"connect_failures", reconnect().failures(), "a connection to gpsd failed; retried with backoff"},
            {"losses", reconnect().losses(), "the connection to gpsd went away; reconnected with backoff"},
            {"lines", lines_, "complete lines read"},
            {"fixes", fixes_, "GNSS fixes emitted"},
            {"skies", skies_, "satellite views emitted"},
            {"gsts", gsts_, "GST error estimates read"},
            {"nmea_lines", nmea_lines_, "NMEA lines gpsd passed through"},
            {"gpsd_errors", gpsd_errors_, "ERROR objects or unparsable JSON from gpsd"},
            {"dropped", dropped_, "reports dropped (not a usable fix, or out of order)"}};
}

const std::array<std::string_view, 3> kGpsdOptionKeys{"host", "port", "ep_errors"};

namespace {

std::string option_or(const DriverSpec& spec, const std::string& key, std::string fallback) {
    auto it = spec.options.find(key);
    return it == spec.options.end() ? std::move(fallback) : it->second;
}

}  // namespace

std::unique_ptr<hal::Source> make_gpsd_source(const DriverSpec& spec, hal::MeasurementSink& sink,
                                              hal::RawTap* tap) {
    // Unknown keys are refused by drivers::make_source against kGpsdOptionKeys.
    GpsdOptions o;
    o.host = option_or(spec, "host", o.host);
    if (o.host.empty()) throw DriverOptionError("host", "driver gpsd: \"host\" is empty");
    o.port = option_or(spec, "port", o.port);
    unsigned port = 0;
    const auto r = std::from_chars(o.port.data(), o.port.data() + o.port.size(), port);
    if (r.ec != std::errc{} || r.ptr != o.port.data() + o.port.size() || port == 0 || port > 65535) {
        throw DriverOptionError("port", "driver gpsd: port \"" + o.port + "\" is not 1..65535");
    }
    const std::string ep = option_or(spec, "ep_errors", "false");
    if (ep != "true" && ep != "false") {
        throw DriverOptionError("ep_errors", "driver gpsd: ep_errors \"" + ep + "\" is not true or false");
    }
    o.decode.ep_errors = ep == "true";
    if (!spec.device.empty()) o.device = spec.device;
    return std::make_unique<GpsdSource>(std::move(o), sink, tap);
}

}  // namespace seampos::drivers::gnss
