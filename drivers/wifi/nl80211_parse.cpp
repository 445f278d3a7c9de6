// The parsing half of nl80211_msg.hpp. Every attribute goes through libnl's
// nla_parse with a policy, so a too-short u32/u64 or an unterminated string is
// rejected by libnl before it is read, and nested trees are walked with
// nla_for_each_nested (bounds-checked by nla_ok).
#include <netlink/attr.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

#include "drivers/wifi/nl80211_msg.hpp"

namespace seampos::drivers::wifi::nl80211 {

namespace {

template <std::size_t N>
struct Policy {
    std::array<nla_policy, N> p{};
    Policy& set(int type, std::uint16_t kind, std::uint16_t minlen = 0) {
        p[static_cast<std::size_t>(type)].type = kind;
        p[static_cast<std::size_t>(type)].minlen = minlen;
        return *this;
    }
    nla_policy* get() { return p.data(); }
};

using TopPolicy = Policy<NL80211_ATTR_MAX + 1>;

TopPolicy& top_policy() {
    static TopPolicy pol = [] {
        TopPolicy t;
        t.set(NL80211_ATTR_WIPHY, NLA_U32).set(NL80211_ATTR_WIPHY_NAME, NLA_STRING);
        t.set(NL80211_ATTR_IFINDEX, NLA_U32).set(NL80211_ATTR_IFNAME, NLA_STRING);
        t.set(NL80211_ATTR_IFTYPE, NLA_U32).set(NL80211_ATTR_WDEV, NLA_U64);
        t.set(NL80211_ATTR_MAC, NLA_UNSPEC, 6).set(NL80211_ATTR_WIPHY_FREQ, NLA_U32);
        t.set(NL80211_ATTR_WIPHY_BANDS, NLA_NESTED).set(NL80211_ATTR_SUPPORTED_IFTYPES, NLA_NESTED);
        t.set(NL80211_ATTR_PEER_MEASUREMENTS, NLA_NESTED).set(NL80211_ATTR_COOKIE, NLA_U64);
        return t;
    }();
    return pol;
}

// Parses a genl message of `family` and command `cmd` into tb. False when it is not one.
bool parse_top(nl_msg* msg, int family, int cmd, std::array<nlattr*, NL80211_ATTR_MAX + 1>& tb) {
    nlmsghdr* nlh = nlmsg_hdr(msg);
    if (family >= 0 && nlh->nlmsg_type != family) return false;
    const genlmsghdr* gnlh = genl_header(nlh);
    if (gnlh == nullptr || gnlh->cmd != cmd) return false;
    return parse_genl_attrs(nlh, tb.data(), NL80211_ATTR_MAX, top_policy().get()) == 0;
}

template <std::size_t N>
bool parse_nested(nlattr* nest, std::array<nlattr*, N>& tb, nla_policy* policy) {
    return nest != nullptr && nla_parse_nested(tb.data(), N - 1, nest, policy) == 0;
}

void merge_freqs(nlattr* bands, std::vector<int>& freqs) {
    static Policy<NL80211_FREQUENCY_ATTR_MAX + 1> fpol = [] {
        Policy<NL80211_FREQUENCY_ATTR_MAX + 1> f;
        f.set(NL80211_FREQUENCY_ATTR_FREQ, NLA_U32).set(NL80211_FREQUENCY_ATTR_DISABLED, NLA_FLAG);
        return f;
    }();
    nlattr* band = nullptr;
    int rem_band = 0;
    nla_for_each_nested(band, bands, rem_band) {
        std::array<nlattr*, NL80211_BAND_ATTR_MAX + 1> tb_band{};
        if (nla_parse_nested(tb_band.data(), NL80211_BAND_ATTR_MAX, band, nullptr) != 0) continue;
        if (tb_band[NL80211_BAND_ATTR_FREQS] == nullptr) continue;
        nlattr* f = nullptr;
        int rem_f = 0;
        nla_for_each_nested(f, tb_band[NL80211_BAND_ATTR_FREQS], rem_f) {
            std::array<nlattr*, NL80211_FREQUENCY_ATTR_MAX + 1> tf{};
            if (!parse_nested(f, tf, fpol.get()) || tf[NL80211_FREQUENCY_ATTR_FREQ] == nullptr) continue;
            if (tf[NL80211_FREQUENCY_ATTR_DISABLED] != nullptr) continue;
            const auto mhz = static_cast<int>(nla_get_u32(tf[NL80211_FREQUENCY_ATTR_FREQ]));
            if (std::find(freqs.begin(), freqs.end(), mhz) == freqs.end()) freqs.push_back(mhz);
        }
    }
}

bool has_ftm_capability(nlattr* pmsr) {
    std::array<nlattr*, NL80211_PMSR_ATTR_MAX + 1> tb{};
    if (nla_parse_nested(tb.data(), NL80211_PMSR_ATTR_MAX, pmsr, nullptr) != 0) return false;
    nlattr* capa = tb[NL80211_PMSR_ATTR_TYPE_CAPA];
    if (capa == nullptr) return false;
    std::array<nlattr*, NL80211_PMSR_TYPE_MAX + 1> types{};
    return nla_parse_nested(types.data(), NL80211_PMSR_TYPE_MAX, capa, nullptr) == 0 &&
           types[NL80211_PMSR_TYPE_FTM] != nullptr;
}

}  // namespace

bool merge_phy(nl_msg* msg, std::vector<Phy>& phys) {
    std::array<nlattr*, NL80211_ATTR_MAX + 1> tb{};
    if (!parse_top(msg, -1, NL80211_CMD_NEW_WIPHY, tb) || tb[NL80211_ATTR_WIPHY] == nullptr) return false;
    const std::uint32_t index = nla_get_u32(tb[NL80211_ATTR_WIPHY]);
    auto it = std::find_if(phys.begin(), phys.end(), [&](const Phy& p) { return p.index == index; });
    if (it == phys.end()) it = phys.insert(phys.end(), Phy{index, "phy" + std::to_string(index), {}, false, false});
    if (tb[NL80211_ATTR_WIPHY_NAME] != nullptr) it->name = nla_get_string(tb[NL80211_ATTR_WIPHY_NAME]);
    if (tb[NL80211_ATTR_WIPHY_BANDS] != nullptr) merge_freqs(tb[NL80211_ATTR_WIPHY_BANDS], it->freqs_mhz);
    if (nlattr* types = tb[NL80211_ATTR_SUPPORTED_IFTYPES]; types != nullptr) {
        std::array<nlattr*, NL80211_IFTYPE_MAX + 1> t{};
        if (nla_parse_nested(t.data(), NL80211_IFTYPE_MAX, types, nullptr) == 0 &&
            t[NL80211_IFTYPE_MONITOR] != nullptr) {
            it->supports_monitor = true;
        }
    }
    if (tb[NL80211_ATTR_PEER_MEASUREMENTS] != nullptr && has_ftm_capability(tb[NL80211_ATTR_PEER_MEASUREMENTS])) {
        it->ftm_initiator = true;
    }
    return true;
}

std::optional<Interface> parse_interface(nl_msg* msg) {
    std::array<nlattr*, NL80211_ATTR_MAX + 1> tb{};
    if (!parse_top(msg, -1, NL80211_CMD_NEW_INTERFACE, tb)) return std::nullopt;
    if (tb[NL80211_ATTR_IFINDEX] == nullptr || tb[NL80211_ATTR_WIPHY] == nullptr) return std::nullopt;
    Interface i;
    i.ifindex = nla_get_u32(tb[NL80211_ATTR_IFINDEX]);
    i.phy = nla_get_u32(tb[NL80211_ATTR_WIPHY]);
    if (tb[NL80211_ATTR_IFNAME] != nullptr) i.name = nla_get_string(tb[NL80211_ATTR_IFNAME]);
    if (tb[NL80211_ATTR_IFTYPE] != nullptr) i.iftype = nla_get_u32(tb[NL80211_ATTR_IFTYPE]);
    if (tb[NL80211_ATTR_WDEV] != nullptr) i.wdev = nla_get_u64(tb[NL80211_ATTR_WDEV]);
    if (tb[NL80211_ATTR_WIPHY_FREQ] != nullptr) i.freq_mhz = static_cast<int>(nla_get_u32(tb[NL80211_ATTR_WIPHY_FREQ]));
    if (tb[NL80211_ATTR_MAC] != nullptr) {
        hal::MacAddress mac{};
        std::memcpy(mac.data(), nla_data(tb[NL80211_ATTR_MAC]), mac.size());
        i.mac = mac;
    }
    return i;
}

std::optional<std::uint64_t> parse_pmsr_cookie(nl_msg* msg) {
    std::array<nlattr*, NL80211_ATTR_MAX + 1> tb{};
    if (!parse_top(msg, -1, NL80211_CMD_PEER_MEASUREMENT_START, tb) || tb[NL80211_ATTR_COOKIE] == nullptr) {
        return std::nullopt;
    }
    return nla_get_u64(tb[NL80211_ATTR_COOKIE]);
}

// ---- peer measurement results ----

namespace {

using FtmPolicy = Policy<NL80211_PMSR_FTM_RESP_ATTR_MAX + 1>;

FtmPolicy& ftm_policy() {
    static FtmPolicy pol = [] {
        FtmPolicy f;
        for (int a : {NL80211_PMSR_FTM_RESP_ATTR_FAIL_REASON, NL80211_PMSR_FTM_RESP_ATTR_BURST_INDEX,
                      NL80211_PMSR_FTM_RESP_ATTR_NUM_FTMR_ATTEMPTS, NL80211_PMSR_FTM_RESP_ATTR_NUM_FTMR_SUCCESSES,
                      NL80211_PMSR_FTM_RESP_ATTR_BUSY_RETRY_TIME, NL80211_PMSR_FTM_RESP_ATTR_RSSI_AVG,
                      NL80211_PMSR_FTM_RESP_ATTR_RSSI_SPREAD}) {
            f.set(a, NLA_U32);
        }
        for (int a : {NL80211_PMSR_FTM_RESP_ATTR_NUM_BURSTS_EXP, NL80211_PMSR_FTM_RESP_ATTR_BURST_DURATION,
                      NL80211_PMSR_FTM_RESP_ATTR_FTMS_PER_BURST}) {
            f.set(a, NLA_U8);
        }
        for (int a : {NL80211_PMSR_FTM_RESP_ATTR_RTT_AVG, NL80211_PMSR_FTM_RESP_ATTR_RTT_VARIANCE,
                      NL80211_PMSR_FTM_RESP_ATTR_RTT_SPREAD, NL80211_PMSR_FTM_RESP_ATTR_DIST_AVG,
                      NL80211_PMSR_FTM_RESP_ATTR_DIST_VARIANCE, NL80211_PMSR_FTM_RESP_ATTR_DIST_SPREAD}) {
            f.set(a, NLA_U64);
        }
        f.set(NL80211_PMSR_FTM_RESP_ATTR_TX_RATE, NLA_NESTED).set(NL80211_PMSR_FTM_RESP_ATTR_RX_RATE, NLA_NESTED);
        return f;
    }();
    return pol;
}

template <class T>
std::optional<T> get(nlattr* a) {
    if (a == nullptr) return std::nullopt;
    if constexpr (sizeof(T) == 1) return static_cast<T>(nla_get_u8(a));
    else if constexpr (sizeof(T) == 4) return static_cast<T>(nla_get_u32(a));
    else return static_cast<T>(nla_get_u64(a));
}

std::optional<FtmResult> parse_ftm(nlattr* data) {
    std::array<nlattr*, NL80211_PMSR_TYPE_MAX + 1> types{};
    if (!parse_nested(data, types, nullptr) || types[NL80211_PMSR_TYPE_FTM] == nullptr) return std::nullopt;
    std::array<nlattr*, NL80211_PMSR_FTM_RESP_ATTR_MAX + 1> t{};
    if (!parse_nested(types[NL80211_PMSR_TYPE_FTM], t, ftm_policy().get())) return std::nullopt;
    FtmResult f;
    f.fail_reason = get<std::uint32_t>(t[NL80211_PMSR_FTM_RESP_ATTR_FAIL_REASON]);
    f.burst_index = get<std::uint32_t>(t[NL80211_PMSR_FTM_RESP_ATTR_BURST_INDEX]);
    f.num_ftmr_attempts = get<std::uint32_t>(t[NL80211_PMSR_FTM_RESP_ATTR_NUM_FTMR_ATTEMPTS]);
    f.num_ftmr_successes = get<std::uint32_t>(t[NL80211_PMSR_FTM_RESP_ATTR_NUM_FTMR_SUCCESSES]);
    f.busy_retry_time_s = get<std::uint32_t>(t[NL80211_PMSR_FTM_RESP_ATTR_BUSY_RETRY_TIME]);
    f.num_bursts_exp = get<std::uint8_t>(t[NL80211_PMSR_FTM_RESP_ATTR_NUM_BURSTS_EXP]);
    f.burst_duration = get<std::uint8_t>(t[NL80211_PMSR_FTM_RESP_ATTR_BURST_DURATION]);
    f.ftms_per_burst = get<std::uint8_t>(t[NL80211_PMSR_FTM_RESP_ATTR_FTMS_PER_BURST]);
    f.rssi_avg_half_dbm = get<std::int32_t>(t[NL80211_PMSR_FTM_RESP_ATTR_RSSI_AVG]);
    f.rssi_spread_half_dbm = get<std::int32_t>(t[NL80211_PMSR_FTM_RESP_ATTR_RSSI_SPREAD]);
    f.rtt_avg_ps = get<std::int64_t>(t[NL80211_PMSR_FTM_RESP_ATTR_RTT_AVG]);
    f.rtt_variance_ps2 = get<std::uint64_t>(t[NL80211_PMSR_FTM_RESP_ATTR_RTT_VARIANCE]);
    f.rtt_spread_ps = get<std::uint64_t>(t[NL80211_PMSR_FTM_RESP_ATTR_RTT_SPREAD]);
    f.dist_avg_mm = get<std::int64_t>(t[NL80211_PMSR_FTM_RESP_ATTR_DIST_AVG]);
    f.dist_variance_mm2 = get<std::uint64_t>(t[NL80211_PMSR_FTM_RESP_ATTR_DIST_VARIANCE]);
    f.dist_spread_mm = get<std::uint64_t>(t[NL80211_PMSR_FTM_RESP_ATTR_DIST_SPREAD]);
    return f;
}

std::optional<PmsrPeerResult> parse_peer(nlattr* peer) {
    static Policy<NL80211_PMSR_PEER_ATTR_MAX + 1> ppol = [] {
        Policy<NL80211_PMSR_PEER_ATTR_MAX + 1> p;
        p.set(NL80211_PMSR_PEER_ATTR_ADDR, NLA_UNSPEC, 6).set(NL80211_PMSR_PEER_ATTR_RESP, NLA_NESTED);
        return p;
    }();
    static Policy<NL80211_PMSR_RESP_ATTR_MAX + 1> rpol = [] {
        Policy<NL80211_PMSR_RESP_ATTR_MAX + 1> r;
        r.set(NL80211_PMSR_RESP_ATTR_STATUS, NLA_U32).set(NL80211_PMSR_RESP_ATTR_HOST_TIME, NLA_U64);
        r.set(NL80211_PMSR_RESP_ATTR_AP_TSF, NLA_U64).set(NL80211_PMSR_RESP_ATTR_FINAL, NLA_FLAG);
        r.set(NL80211_PMSR_RESP_ATTR_DATA, NLA_NESTED);
        return r;
    }();
    std::array<nlattr*, NL80211_PMSR_PEER_ATTR_MAX + 1> tp{};
    if (!parse_nested(peer, tp, ppol.get()) || tp[NL80211_PMSR_PEER_ATTR_ADDR] == nullptr) return std::nullopt;
    std::array<nlattr*, NL80211_PMSR_RESP_ATTR_MAX + 1> tr{};
    if (!parse_nested(tp[NL80211_PMSR_PEER_ATTR_RESP], tr, rpol.get()) || tr[NL80211_PMSR_RESP_ATTR_STATUS] == nullptr) {
        return std::nullopt;
    }
    PmsrPeerResult r;
    std::memcpy(r.addr.data(), nla_data(tp[NL80211_PMSR_PEER_ATTR_ADDR]), r.addr.size());
    r.status = nla_get_u32(tr[NL80211_PMSR_RESP_ATTR_STATUS]);
    r.host_time_boottime_ns = get<std::uint64_t>(tr[NL80211_PMSR_RESP_ATTR_HOST_TIME]);
    r.ap_tsf_us = get<std::uint64_t>(tr[NL80211_PMSR_RESP_ATTR_AP_TSF]);
    r.final = tr[NL80211_PMSR_RESP_ATTR_FINAL] != nullptr;
    if (tr[NL80211_PMSR_RESP_ATTR_DATA] != nullptr) r.ftm = parse_ftm(tr[NL80211_PMSR_RESP_ATTR_DATA]);
    return r;
}

}  // namespace

std::optional<PmsrResult> parse_pmsr_result(nl_msg* msg, int family) {
    std::array<nlattr*, NL80211_ATTR_MAX + 1> tb{};
    if (!parse_top(msg, family, NL80211_CMD_PEER_MEASUREMENT_RESULT, tb)) return std::nullopt;
    std::array<nlattr*, NL80211_PMSR_ATTR_MAX + 1> tm{};
    if (!parse_nested(tb[NL80211_ATTR_PEER_MEASUREMENTS], tm, nullptr) || tm[NL80211_PMSR_ATTR_PEERS] == nullptr) {
        return std::nullopt;
    }
    PmsrResult out;
    out.wiphy = get<std::uint32_t>(tb[NL80211_ATTR_WIPHY]);
    out.wdev = get<std::uint64_t>(tb[NL80211_ATTR_WDEV]);
    out.cookie = get<std::uint64_t>(tb[NL80211_ATTR_COOKIE]);
    nlattr* peer = nullptr;
    int rem = 0;
    nla_for_each_nested(peer, tm[NL80211_PMSR_ATTR_PEERS], rem) {
        auto r = parse_peer(peer);
        if (!r) return std::nullopt;
        out.peers.push_back(std::move(*r));
    }
    if (out.peers.empty()) return std::nullopt;
    return out;
}

std::optional<PmsrResult> parse_pmsr_result(std::span<const std::uint8_t> bytes, int family) {
    NlMsg msg = message_from_bytes(bytes);
    if (!msg) return std::nullopt;
    return parse_pmsr_result(msg.get(), family);
}

std::optional<hal::WifiRange> to_wifi_range(const PmsrPeerResult& peer, const std::string& device,
                                            hal::MonoTime t_rx) {
    if (peer.status != NL80211_PMSR_STATUS_SUCCESS || !peer.ftm) return std::nullopt;
    const FtmResult& f = *peer.ftm;
    if (!f.dist_avg_mm && !f.rtt_avg_ps) return std::nullopt;
    constexpr double kMetresPerPsOneWay = kSpeedOfLightMps * 1e-12 / 2.0;  // RTT covers the path twice
    hal::WifiRange r;
    r.device = device;
    r.t = t_rx;
    r.bssid = peer.addr;
    r.rtt_ps = f.rtt_avg_ps;
    r.range_m = f.dist_avg_mm ? static_cast<double>(*f.dist_avg_mm) / 1000.0
                              : static_cast<double>(*f.rtt_avg_ps) * kMetresPerPsOneWay;
    if (f.dist_avg_mm && f.dist_variance_mm2) {
        r.range_var_m2 = static_cast<double>(*f.dist_variance_mm2) * 1e-6;
    } else if (f.rtt_variance_ps2) {
        r.range_var_m2 = static_cast<double>(*f.rtt_variance_ps2) * kMetresPerPsOneWay * kMetresPerPsOneWay;
    } else if (f.dist_avg_mm && f.dist_spread_mm) {
        const double half = static_cast<double>(*f.dist_spread_mm) / 2000.0;
        r.range_var_m2 = half * half;
    } else if (f.rtt_spread_ps) {
        const double half = static_cast<double>(*f.rtt_spread_ps) * kMetresPerPsOneWay / 2.0;
        r.range_var_m2 = half * half;
    } else {
        r.range_var_m2 = std::numeric_limits<double>::quiet_NaN();
    }
    r.bursts_attempted = static_cast<int>(f.num_ftmr_attempts.value_or(0));
    r.bursts_successful = static_cast<int>(f.num_ftmr_successes.value_or(0));
    return r;
}

}  // namespace seampos::drivers::wifi::nl80211
