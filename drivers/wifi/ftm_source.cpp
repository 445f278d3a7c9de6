#include "drivers/wifi/ftm_source.hpp"

#include <net/if.h>
#include <netlink/genl/genl.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <deque>

#include "drivers/common/parse_number.hpp"
#include "drivers/wifi/nl80211_socket.hpp"

namespace seampos::drivers::wifi {

namespace nl = nl80211;

namespace {

// The recording stream the results are tapped to (docs/recording-format.md).
constexpr std::string_view kFtmStream = "ftm.pcap";

nl::NlMsg copy_message(nl_msg* msg) { return nl::message_from_bytes(nl::message_bytes(msg)); }

std::optional<std::uint8_t> genl_command(nl_msg* msg) {
    nlmsghdr* h = nlmsg_hdr(msg);
    if (!genlmsg_valid_hdr(h, 0)) return std::nullopt;
    return static_cast<const genlmsghdr*>(nlmsg_data(h))->cmd;
}

std::optional<std::uint64_t> cookie_of(nl_msg* msg) {
    nlattr* a = nlmsg_find_attr(nlmsg_hdr(msg), GENL_HDRLEN, NL80211_ATTR_COOKIE);
    if (a == nullptr || nla_len(a) < 8) return std::nullopt;
    return nla_get_u64(a);
}

class Nl80211FtmTransport final : public FtmTransport {
public:
    Nl80211FtmTransport() {
        // subscribe() makes the socket non-blocking and turns the sequence check
        // off, which the unsolicited results (sequence 0) need. The group itself
        // adds nothing the source uses: results are unicast to this socket.
        socket_.subscribe("mlme");
    }
    int family() const override { return socket_.family(); }
    int fd() const override { return socket_.fd(); }
    std::vector<std::uint8_t> family_announcement() const override { return socket_.family_announcement(); }

    StartReply start(nl::NlMsg request) override {
        StartReply out;
        bool have_cookie = false;
        // genl answers inside sendmsg(), so the reply and the ACK are queued when
        // request() reads; a result that overtakes the ACK is kept for receive().
        out.error = socket_.request(std::move(request), [&](nl_msg* m) {
            if (auto c = nl::parse_pmsr_cookie(m)) {
                out.cookie = *c;
                have_cookie = true;
            } else if (auto copy = copy_message(m)) {
                early_.push_back(std::move(copy));
            }
        });
        if (out.error == 0 && !have_cookie) out.error = -EPROTO;
        return out;
    }

    void receive(const std::function<void(nl_msg*)>& on_message) override {
        while (!early_.empty()) {
            nl::NlMsg m = std::move(early_.front());
            early_.pop_front();
            on_message(m.get());
        }
        socket_.drain(on_message);
    }

private:
    nl::Socket socket_;
    std::deque<nl::NlMsg> early_;
};

}  // namespace

std::unique_ptr<FtmTransport> make_nl80211_ftm_transport() { return std::make_unique<Nl80211FtmTransport>(); }

// ---- targets ----

namespace {

hal::MacAddress parse_mac_text(std::string_view text) {
    const auto mac = hal::MacAddress::parse(text);
    if (!mac) throw std::invalid_argument("bad BSSID \"" + std::string(text) + "\"");
    return *mac;
}

nl::FtmPeer parse_target(std::string_view item) {
    const auto at = item.find('@');
    if (at == std::string_view::npos) {
        throw std::invalid_argument("target \"" + std::string(item) + "\": expected BSSID@freq");
    }
    nl::FtmPeer peer;
    peer.addr = parse_mac_text(item.substr(0, at));
    int value = 0;
    if (!parse_whole(item.substr(at + 1), value)) {
        throw std::invalid_argument("target \"" + std::string(item) + "\": bad frequency or channel");
    }
    const auto freq = value >= 1000 ? std::optional<int>(value) : nl::channel_to_freq_mhz(value);
    if (!freq || !nl::freq_to_channel(*freq)) {
        throw std::invalid_argument("target \"" + std::string(item) + "\": no such 2.4/5 GHz channel");
    }
    // 20 MHz HT: what every FTM initiator (iwlwifi) supports. The kernel requires
    // a preamble outside DMG (pmsr_parse_ftm), so it is always given.
    peer.channel = nl::Channel{*freq, NL80211_CHAN_WIDTH_20, *freq};
    peer.ftm.preamble = NL80211_PREAMBLE_HT;
    return peer;
}

}  // namespace

std::vector<nl::FtmPeer> parse_ftm_targets(const std::string& text) {
    std::vector<nl::FtmPeer> out;
    std::size_t from = 0;
    while (from <= text.size()) {
        const auto comma = std::min(text.find(',', from), text.size());
        std::string_view item(text.data() + from, comma - from);
        while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
        while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
        if (item.empty()) throw std::invalid_argument("empty target in \"" + text + "\"");
        out.push_back(parse_target(item));
        from = comma + 1;
    }
    return out;
}

// ---- the source ----

FtmSource::FtmSource(FtmOptions options, hal::MeasurementSink& sink, hal::RawTap* tap, TransportFactory factory,
                     std::optional<std::uint32_t> ifindex)
    : ReopeningSource(options.backoff, sink),
      options_(std::move(options)),
      tap_(tap),
      factory_(std::move(factory)),
      ifindex_(ifindex) {
    if (options_.targets.empty()) throw std::invalid_argument("wifi-ftm: no targets");
    if (options_.interval <= hal::Duration::zero()) throw std::invalid_argument("wifi-ftm: interval must be positive");
    if (options_.timeout <= hal::Duration::zero()) throw std::invalid_argument("wifi-ftm: timeout must be positive");
}

std::string FtmSource::name() const { return "wifi-ftm:" + options_.interface; }

nl::FtmRequest FtmSource::request() const {
    nl::FtmRequest r;
    r.ifindex = ifindex_.value_or(0);
    r.peers = options_.targets;
    // The kernel's own timeout for the whole session, in ms.
    r.timeout_ms = static_cast<std::uint32_t>(std::chrono::duration_cast<std::chrono::milliseconds>(options_.timeout).count());
    return r;
}

ReopeningSource::OpenResult FtmSource::open_device(hal::MonoTime) {
    try {
        if (!ifindex_) {
            const unsigned index = if_nametoindex(options_.interface.c_str());
            if (index == 0) throw std::runtime_error("wifi-ftm: no interface " + options_.interface);
            ifindex_ = index;
        }
        transport_ = factory_();
        if (!transport_) throw std::runtime_error("wifi-ftm: no transport");
    } catch (const std::exception& e) {
        return OpenResult::failed(e.what());
    }
    return OpenResult::ok(options_.interface);
}

void FtmSource::on_opened(hal::MonoTime now) {
    const auto announcement = transport_->family_announcement();
    if (!announcement.empty()) tap(now, announcement);
    next_start_ = now;
    on_open_wake(now);
}

std::optional<hal::MonoTime> FtmSource::open_wake_at() const {
    std::optional<hal::MonoTime> t = next_start_;
    if (session_ && (!t || session_->deadline < *t)) t = session_->deadline;
    return t;
}

void FtmSource::on_open_wake(hal::MonoTime now) {
    if (session_ && now >= session_->deadline) {
        ++counters_.timeouts;
        session_.reset();
    }
    if (next_start_ && now >= *next_start_) {
        // Sessions do not overlap (the kernel refuses a second one on the same
        // interface with -EBUSY); a due interval while one runs is skipped.
        if (session_) ++counters_.skipped_intervals;
        else start_session(now);
        // Next interval on the original grid; a long stall does not cause a burst.
        do *next_start_ += options_.interval;
        while (*next_start_ <= now);
    }
}

void FtmSource::start_session(hal::MonoTime now) {
    const FtmTransport::StartReply reply = transport_->start(nl::build_pmsr_start(transport_->family(), request()));
    if (reply.error != 0) {
        ++counters_.request_errors;
        return;
    }
    ++counters_.requests;
    session_ = Session{reply.cookie, now + options_.timeout};
    // A result that overtook the ACK is waiting already.
    on_readable(now);
}

void FtmSource::on_readable(hal::MonoTime now) {
    if (!transport_) return;
    transport_->receive([&](nl_msg* m) { handle(m, now); });
}

void FtmSource::handle(nl_msg* msg, hal::MonoTime now) {
    const auto cmd = genl_command(msg);
    if (nlmsg_hdr(msg)->nlmsg_type != transport_->family() || !cmd) {
        ++counters_.bad_messages;
        return;
    }
    if (*cmd == NL80211_CMD_PEER_MEASUREMENT_COMPLETE) {
        if (session_ && cookie_of(msg) == session_->cookie) {
            ++counters_.completions;
            session_.reset();
        }
        return;
    }
    if (*cmd != NL80211_CMD_PEER_MEASUREMENT_RESULT) return;  // another nl80211 event: not ours
    const auto result = nl::parse_pmsr_result(msg, transport_->family());
    if (!result) {
        ++counters_.bad_messages;
        return;
    }
    handle_result(msg, *result, now);
}

void FtmSource::handle_result(nl_msg* msg, const nl::PmsrResult& result, hal::MonoTime now) {
    ++counters_.results;
    tap(now, nl::message_bytes(msg));
    if (!session_ || result.cookie != session_->cookie) ++counters_.stale_results;
    for (const nl::PmsrPeerResult& peer : result.peers) {
        if (auto r = nl::to_wifi_range(peer, options_.device, now)) {
            ++counters_.ranges;
            sink().on_measurement(std::move(*r));
        } else {
            ++counters_.failed_peers;
        }
    }
}

void FtmSource::tap(hal::MonoTime t, std::span<const std::uint8_t> bytes) {
    if (tap_ == nullptr) return;
    tap_->on_raw(options_.device, kFtmStream, t,
                 std::span<const char>(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

hal::Counters FtmSource::counters() const {
    const FtmCounters& c = counters_;
    return {{"requests", c.requests, "FTM measurement requests sent to nl80211"},
            {"request_errors", c.request_errors, "FTM requests the kernel refused"},
            {"results", c.results, "FTM result messages received"},
            {"ranges", c.ranges, "ranges emitted"},
            {"failed_peers", c.failed_peers, "per-peer results that carried no range"},
            {"completions", c.completions, "measurement sessions the kernel reported complete"},
            {"timeouts", c.timeouts, "sessions given up after timeout_s with no completion"},
            {"stale_results", c.stale_results, "results of a session no longer current, dropped"},
            {"bad_messages", c.bad_messages, "netlink messages that did not parse, dropped"},
            {"skipped_intervals", c.skipped_intervals,
             "intervals skipped because the previous session was still running"},
            {"open_failures", reconnect().failures(), "an open failed; retried with backoff"}};
}

// ---- registry ----

const std::array<std::string_view, 4> kFtmOptionKeys{"interface", "targets", "interval_s", "timeout_s"};

namespace {

hal::Duration seconds_option(const DriverSpec& spec, const char* key, hal::Duration fallback) {
    const auto it = spec.options.find(key);
    if (it == spec.options.end()) return fallback;
    double s = 0.0;
    if (!parse_whole(std::string_view(it->second), s) || !std::isfinite(s) || s <= 0.0 || s > 86400.0) {
        throw DriverOptionError(key, std::string("driver wifi-ftm: ") + key + " must be a positive number of seconds");
    }
    return std::chrono::duration_cast<hal::Duration>(std::chrono::duration<double>(s));
}

}  // namespace

std::unique_ptr<hal::Source> make_ftm_source(const DriverSpec& spec, hal::MeasurementSink& sink, hal::RawTap* tap) {
    FtmOptions o;
    if (auto it = spec.options.find("interface"); it != spec.options.end()) o.interface = it->second;
    if (o.interface.empty() || o.interface.size() >= IFNAMSIZ) {
        throw DriverOptionError("interface", "driver wifi-ftm: interface name must be 1-15 characters");
    }
    const auto targets = spec.options.find("targets");
    if (targets == spec.options.end()) throw DriverOptionError("targets", "driver wifi-ftm: targets is required");
    try {
        o.targets = parse_ftm_targets(targets->second);
    } catch (const std::invalid_argument& e) {
        throw DriverOptionError("targets", std::string("driver wifi-ftm: ") + e.what());
    }
    o.interval = seconds_option(spec, "interval_s", o.interval);
    o.timeout = seconds_option(spec, "timeout_s", o.timeout);
    if (!spec.device.empty()) o.device = spec.device;
    return std::make_unique<FtmSource>(std::move(o), sink, tap);
}

}  // namespace seampos::drivers::wifi
