#include "drivers/wifi/monitor_source.hpp"

#include <linux/if_packet.h>
#include <net/ethernet.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <stdexcept>

#include "drivers/common/clock_pair.hpp"
#include "drivers/wifi/nl80211_socket.hpp"

namespace seampos::drivers::wifi {

// ---- pure parts ----

std::vector<sock_filter> beacon_filter(std::uint32_t snaplen) {
    return {
        BPF_STMT(BPF_LD | BPF_B | BPF_ABS, 3),   // A = it_len high byte
        BPF_STMT(BPF_ALU | BPF_LSH | BPF_K, 8),
        BPF_STMT(BPF_MISC | BPF_TAX, 0),         // X = high << 8
        BPF_STMT(BPF_LD | BPF_B | BPF_ABS, 2),   // A = it_len low byte
        BPF_STMT(BPF_ALU | BPF_OR | BPF_X, 0),   // A = it_len
        BPF_STMT(BPF_MISC | BPF_TAX, 0),         // X = it_len: start of the 802.11 header
        BPF_STMT(BPF_LD | BPF_B | BPF_IND, 0),   // A = frame control byte 0
        BPF_JUMP(BPF_JMP | BPF_JEQ | BPF_K, 0x80, 0, 1),
        BPF_STMT(BPF_RET | BPF_K, snaplen),
        BPF_STMT(BPF_RET | BPF_K, 0),
    };
}

std::vector<nl80211::Channel> parse_channel_list(const std::string& text) {
    std::vector<nl80211::Channel> out;
    std::size_t start = 0;
    while (start <= text.size()) {
        const std::size_t comma = std::min(text.find(',', start), text.size());
        std::string item = text.substr(start, comma - start);
        while (!item.empty() && item.front() == ' ') item.erase(item.begin());
        while (!item.empty() && item.back() == ' ') item.pop_back();
        int v = 0;
        const auto r = std::from_chars(item.data(), item.data() + item.size(), v);
        if (item.empty() || r.ec != std::errc{} || r.ptr != item.data() + item.size()) {
            throw std::invalid_argument("\"" + item + "\" is not a channel number or frequency");
        }
        const auto freq = v >= 1000 ? (nl80211::freq_to_channel(v) ? std::optional<int>(v) : std::nullopt)
                                    : nl80211::channel_to_freq_mhz(v);
        if (!freq) throw std::invalid_argument("\"" + item + "\" is not a 2.4/5 GHz channel");
        out.push_back({*freq, NL80211_CHAN_WIDTH_20_NOHT, 0});
        start = comma + 1;
    }
    return out;
}

// ---- the source ----

namespace {

// SIOCGIFFLAGS/SIOCSIFFLAGS through any socket; returns -errno on failure.
int get_flags(const std::string& ifname, short& flags) {
    const UniqueFd s(::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0));
    if (!s) return -errno;
    ifreq ifr{};
    std::strncpy(ifr.ifr_name, ifname.c_str(), IFNAMSIZ - 1);
    if (::ioctl(s.get(), SIOCGIFFLAGS, &ifr) < 0) return -errno;
    flags = ifr.ifr_flags;
    return 0;
}

int set_flags(const std::string& ifname, short flags) {
    const UniqueFd s(::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0));
    if (!s) return -errno;
    ifreq ifr{};
    std::strncpy(ifr.ifr_name, ifname.c_str(), IFNAMSIZ - 1);
    ifr.ifr_flags = flags;
    return ::ioctl(s.get(), SIOCSIFFLAGS, &ifr) < 0 ? -errno : 0;
}

std::string errtext(int e) { return std::strerror(e < 0 ? -e : e); }

// The tightest of three clock-pair samples bounds the offset (drivers/common/clock_pair.hpp).
std::int64_t sample_realtime_minus_mono() { return realtime_minus_mono_ns(sample_clock_pair()); }

std::uint32_t pick_phy(const std::vector<nl80211::Phy>& phys, const std::optional<std::string>& want) {
    for (const auto& p : phys) {
        if (want ? (p.name == *want || std::to_string(p.index) == *want) : p.supports_monitor) return p.index;
    }
    throw std::runtime_error(want ? "no phy " + *want : std::string("no phy supports monitor mode"));
}

}  // namespace

MonitorSource::MonitorSource(MonitorOptions options, hal::MeasurementSink& sink, hal::RawTap* tap)
    : ReopeningSource(options.backoff, sink), options_(std::move(options)), tap_(tap) {
    if (options_.interface.empty() || options_.interface.size() >= IFNAMSIZ) {
        throw std::invalid_argument("wifi-monitor: interface name must be 1-15 characters");
    }
    if (options_.dwell <= hal::Duration::zero()) options_.dwell = 200ms;
    if (options_.max_frames_per_read == 0) options_.max_frames_per_read = 1;
}

MonitorSource::~MonitorSource() { teardown(); }

std::string MonitorSource::name() const { return "wifi-monitor:" + options_.device; }

void MonitorSource::setup_interface() {
    const bool need_nl = options_.create || !options_.channels.empty();
    if (need_nl && !nl_) nl_ = std::make_unique<nl80211::Socket>();
    if (options_.create && !created_) {
        bool reuse = false;
        for (const auto& i : nl80211::list_interfaces(*nl_)) {
            reuse = reuse || (i.name == options_.interface && i.iftype == NL80211_IFTYPE_MONITOR);
        }
        if (!reuse) {
            const auto phy = pick_phy(nl80211::list_phys(*nl_), options_.phy);
            nl80211::create_monitor(*nl_, phy, options_.interface, nl80211::MonitorFlags{});
            created_ = true;
        }
    }
    ifindex_ = ::if_nametoindex(options_.interface.c_str());
    if (ifindex_ == 0) throw std::runtime_error(options_.interface + ": " + errtext(errno));
    short flags = 0;
    if (int e = get_flags(options_.interface, flags); e < 0) throw std::runtime_error("SIOCGIFFLAGS: " + errtext(e));
    if ((flags & IFF_UP) == 0) {
        if (int e = set_flags(options_.interface, static_cast<short>(flags | IFF_UP)); e < 0) {
            throw std::runtime_error("bringing " + options_.interface + " up: " + errtext(e));
        }
        brought_up_ = true;
    }
    if (!options_.channels.empty()) {
        channel_index_ = 0;
        nl80211::set_channel(*nl_, ifindex_, options_.channels[0]);
    }
}

void MonitorSource::open_socket() {
    // Protocol 0 receives nothing until bind, so the filter is in place first.
    fd_.reset(::socket(AF_PACKET, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
    if (!fd_) throw std::runtime_error("AF_PACKET socket: " + errtext(errno));
    auto filter = beacon_filter();
    sock_fprog prog{static_cast<unsigned short>(filter.size()), filter.data()};
    const int on = 1;
    if (::setsockopt(fd_.get(), SOL_SOCKET, SO_ATTACH_FILTER, &prog, sizeof prog) < 0 ||
        ::setsockopt(fd_.get(), SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) < 0) {
        throw std::runtime_error("AF_PACKET setsockopt: " + errtext(errno));
    }
    // A larger buffer rides out event-loop stalls; failure only costs drops.
    ::setsockopt(fd_.get(), SOL_SOCKET, SO_RCVBUF, &options_.rcvbuf_bytes, sizeof options_.rcvbuf_bytes);
    sockaddr_ll sll{};
    sll.sll_family = AF_PACKET;
    sll.sll_protocol = htons(ETH_P_ALL);
    sll.sll_ifindex = static_cast<int>(ifindex_);
    if (::bind(fd_.get(), reinterpret_cast<sockaddr*>(&sll), sizeof sll) < 0) {
        throw std::runtime_error("bind to " + options_.interface + ": " + errtext(errno));
    }
}

ReopeningSource::OpenResult MonitorSource::open_device(hal::MonoTime) {
    try {
        setup_interface();
        open_socket();
    } catch (const std::exception& e) {
        return OpenResult::failed(e.what());
    }
    return OpenResult::ok(options_.interface);
}

void MonitorSource::on_opened(hal::MonoTime now) {
    if (options_.channels.size() > 1) next_hop_at_ = now + options_.dwell;
}

void MonitorSource::close_device() {
    fd_.reset();
    next_hop_at_.reset();
}

void MonitorSource::on_open_wake(hal::MonoTime now) {
    if (next_hop_at_ && now >= *next_hop_at_) hop(now);
}

void MonitorSource::hop(hal::MonoTime now) {
    channel_index_ = (channel_index_ + 1) % options_.channels.size();
    try {
        nl80211::set_channel(*nl_, ifindex_, options_.channels[channel_index_]);
        ++hops_;
    } catch (const nl80211::Nl80211Error&) {
        ++hop_errors_;  // e.g. -EBUSY while another interface holds the radio; the next hop retries
    }
    // Keep the plan's phase: a late wake-up does not stretch every later dwell.
    *next_hop_at_ += options_.dwell;
    if (*next_hop_at_ <= now) *next_hop_at_ = now + options_.dwell;
}

bool MonitorSource::read_one(std::int64_t realtime_minus_mono_ns, std::vector<std::uint8_t>& buf) {
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
    iovec iov{buf.data(), buf.size()};
    msghdr mh{};
    mh.msg_iov = &iov;
    mh.msg_iovlen = 1;
    mh.msg_control = control;
    mh.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(fd_.get(), &mh, MSG_DONTWAIT);
    if (n < 0) return false;
    std::optional<std::int64_t> t_real;
    for (cmsghdr* c = CMSG_FIRSTHDR(&mh); c != nullptr; c = CMSG_NXTHDR(&mh, c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
            timespec ts{};
            std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
            t_real = timespec_to_ns(ts);
        }
    }
    std::int64_t t_mono = 0;
    if (t_real) {
        t_mono = *t_real - realtime_minus_mono_ns;
    } else {
        ++no_timestamp_;  // never seen on Linux; the read time is the best left
        timespec now{};
        ::clock_gettime(CLOCK_MONOTONIC, &now);
        t_mono = timespec_to_ns(now).value_or(0);
    }
    const std::span<const std::uint8_t> frame(buf.data(), static_cast<std::size_t>(n));
    const hal::MonoTime t_rx = hal::mono_from_ns(t_mono);
    if (tap_ != nullptr) {
        tap_->on_raw(options_.device, "wifi.pcap", t_rx,
                     {reinterpret_cast<const char*>(frame.data()), frame.size()});
    }
    if (auto beacon = decode_monitor_frame(frame, t_rx, options_.device, frames_)) sink().on_measurement(*beacon);
    return true;
}

void MonitorSource::on_readable(hal::MonoTime now) {
    if (!fd_) return;
    std::vector<std::uint8_t> buf(65536);
    const std::int64_t offset = sample_realtime_minus_mono();
    for (std::size_t i = 0; i < options_.max_frames_per_read; ++i) {
        if (read_one(offset, buf)) continue;
        if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) break;
        ++read_errors_;
        // The interface went away (deleted, driver unloaded) or down.
        if (errno == ENETDOWN || errno == ENXIO || errno == ENODEV) lose(now, options_.interface + ": " + errtext(errno));
        break;
    }
    tpacket_stats st{};
    socklen_t len = sizeof st;
    if (fd_ && ::getsockopt(fd_.get(), SOL_PACKET, PACKET_STATISTICS, &st, &len) == 0) kernel_drops_ += st.tp_drops;
}

void MonitorSource::teardown() {
    fd_.reset();
    try {
        if (created_ && nl_) {
            nl80211::delete_interface(*nl_, ifindex_);
        } else if (brought_up_) {
            short flags = 0;
            if (get_flags(options_.interface, flags) == 0) set_flags(options_.interface, static_cast<short>(flags & ~IFF_UP));
        }
    } catch (const std::exception&) {
        // Teardown runs from the destructor: the interface may already be gone.
    }
    created_ = false;
    brought_up_ = false;
}

hal::Counters MonitorSource::counters() const {
    hal::Counters out = list_counters(frames_);
    out.insert(
        out.end(),
        {{"kernel_drops", kernel_drops_, "frames the kernel dropped before we read them (PACKET_STATISTICS)"},
         {"read_errors", read_errors_, "socket reads that failed"},
         {"no_timestamp", no_timestamp_, "frames without a radiotap timestamp (kernel time used)"},
         {"hops", hops_, "channel hops made"},
         {"hop_errors", hop_errors_, "channel hops the kernel refused"}});
    return out;
}

// ---- registry ----

const std::array<std::string_view, 6> kMonitorOptionKeys{"interface", "phy", "create", "channel", "freq",
                                                         "dwell_ms"};

std::unique_ptr<hal::Source> make_monitor_source(const DriverSpec& spec, hal::MeasurementSink& sink,
                                                 hal::RawTap* tap) {
    MonitorOptions o;
    const auto opt = [&](const char* k) -> const std::string* {
        auto it = spec.options.find(k);
        return it == spec.options.end() ? nullptr : &it->second;
    };
    if (const auto* v = opt("interface")) o.interface = *v;
    if (const auto* v = opt("phy")) o.phy = *v;
    if (const auto* v = opt("create")) {
        if (*v != "true" && *v != "false") throw DriverOptionError("create", "driver wifi-monitor: create must be true or false");
        o.create = *v == "true";
    }
    if (opt("channel") && opt("freq")) throw DriverOptionError("freq", "driver wifi-monitor: give channel or freq, not both");
    for (const char* key : {"channel", "freq"}) {
        if (const auto* v = opt(key)) {
            try {
                o.channels = parse_channel_list(*v);
            } catch (const std::invalid_argument& e) {
                throw DriverOptionError(key, std::string("driver wifi-monitor: ") + e.what());
            }
        }
    }
    if (const auto* v = opt("dwell_ms")) {
        int ms = 0;
        const auto r = std::from_chars(v->data(), v->data() + v->size(), ms);
        if (r.ec != std::errc{} || r.ptr != v->data() + v->size() || ms <= 0) {
            throw DriverOptionError("dwell_ms", "driver wifi-monitor: dwell_ms must be a positive integer");
        }
        o.dwell = std::chrono::milliseconds(ms);
    }
    if (!spec.device.empty()) o.device = spec.device;
    return std::make_unique<MonitorSource>(std::move(o), sink, tap);
}

}  // namespace seampos::drivers::wifi
