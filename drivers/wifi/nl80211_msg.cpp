#include "drivers/wifi/nl80211_msg.hpp"

#include <netlink/attr.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace seampos::drivers::wifi::nl80211 {

void NlMsgDeleter::operator()(nl_msg* m) const { nlmsg_free(m); }

std::span<const std::uint8_t> message_bytes(nl_msg* msg) {
    const nlmsghdr* h = nlmsg_hdr(msg);
    return {reinterpret_cast<const std::uint8_t*>(h), h->nlmsg_len};
}

NlMsg message_from_bytes(std::span<const std::uint8_t> bytes) {
    nlmsghdr head{};
    if (bytes.size() < sizeof head) return nullptr;
    std::memcpy(&head, bytes.data(), sizeof head);
    if (head.nlmsg_len < NLMSG_HDRLEN || head.nlmsg_len > bytes.size()) return nullptr;
    // nlmsg_convert copies nlmsg_len bytes from the header; hand it an aligned copy
    // because the input (a pcap record, a fuzz buffer) need not be aligned.
    std::vector<std::uint32_t> aligned((head.nlmsg_len + 3) / 4);
    std::memcpy(aligned.data(), bytes.data(), head.nlmsg_len);
    return NlMsg(nlmsg_convert(reinterpret_cast<nlmsghdr*>(aligned.data())));
}

// ---- generic-netlink framing ----

bool put_genl_header(nl_msg* msg, std::uint32_t port, std::uint32_t seq, int family, int flags,
                     std::uint8_t cmd, std::uint8_t version) {
    nlmsghdr* nlh = nlmsg_put(msg, port, seq, family, GENL_HDRLEN, flags);
    if (nlh == nullptr) return false;
    genlmsghdr hdr{};
    hdr.cmd = cmd;
    hdr.version = version;
    std::memcpy(nlmsg_data(nlh), &hdr, sizeof hdr);
    return true;
}

const genlmsghdr* genl_header(nlmsghdr* nlh) {
    if (!nlmsg_valid_hdr(nlh, GENL_HDRLEN)) return nullptr;
    return static_cast<const genlmsghdr*>(nlmsg_data(nlh));
}

int parse_genl_attrs(nlmsghdr* nlh, nlattr** tb, int max_type, const nla_policy* policy) {
    return nlmsg_parse(nlh, GENL_HDRLEN, tb, max_type, policy);
}

// ---- channels ----

std::optional<int> channel_to_freq_mhz(int channel) {
    if (channel == 14) return 2484;
    if (channel >= 1 && channel <= 13) return 2407 + 5 * channel;
    if (channel >= 32 && channel <= 177) return 5000 + 5 * channel;
    return std::nullopt;
}

std::optional<int> freq_to_channel(int freq_mhz) {
    if (freq_mhz == 2484) return 14;
    if (freq_mhz >= 2412 && freq_mhz <= 2472 && (freq_mhz - 2407) % 5 == 0) return (freq_mhz - 2407) / 5;
    if (freq_mhz >= 5160 && freq_mhz <= 5885 && freq_mhz % 5 == 0) return (freq_mhz - 5000) / 5;
    return std::nullopt;
}

// ---- building ----

namespace {

// A genl message for nl80211. libnl only fails to allocate when out of memory;
// the attribute puts below cannot overflow the default page-sized buffer for the
// sizes seampos sends, and nla_put failures are still checked once at the end.
NlMsg new_message(int family, std::uint8_t cmd, int flags) {
    NlMsg msg(nlmsg_alloc());
    if (!msg) throw std::bad_alloc();
    if (!put_genl_header(msg.get(), NL_AUTO_PORT, NL_AUTO_SEQ, family, flags, cmd, 0)) throw std::bad_alloc();
    return msg;
}

struct Putter {
    nl_msg* msg;
    int err = 0;
    void u8(int type, std::uint8_t v) { err = err ? err : nla_put_u8(msg, type, v); }
    void u16(int type, std::uint16_t v) { err = err ? err : nla_put_u16(msg, type, v); }
    void u32(int type, std::uint32_t v) { err = err ? err : nla_put_u32(msg, type, v); }
    void s32(int type, std::int32_t v) { err = err ? err : nla_put_s32(msg, type, v); }
    void u64(int type, std::uint64_t v) { err = err ? err : nla_put_u64(msg, type, v); }
    void s64(int type, std::int64_t v) { err = err ? err : nla_put_s64(msg, type, v); }
    void flag(int type, bool on = true) { if (on) err = err ? err : nla_put_flag(msg, type); }
    void str(int type, const std::string& v) { err = err ? err : nla_put_string(msg, type, v.c_str()); }
    void mac(int type, const hal::MacAddress& a) { err = err ? err : nla_put(msg, type, 6, a.data()); }
    nlattr* open(int type) {
        nlattr* n = err ? nullptr : nla_nest_start(msg, type);
        if (n == nullptr && !err) err = -NLE_NOMEM;
        return n;
    }
    void close(nlattr* n) { if (n != nullptr && !err) err = nla_nest_end(msg, n); }
    template <class T> void opt_u(int type, const std::optional<T>& v) {
        if (!v) return;
        if constexpr (sizeof(T) == 1) u8(type, *v);
        else if constexpr (std::is_signed_v<T> && sizeof(T) == 4) s32(type, *v);
        else if constexpr (sizeof(T) == 4) u32(type, *v);
        else if constexpr (std::is_signed_v<T>) s64(type, *v);
        else u64(type, *v);
    }
};

NlMsg finish(NlMsg msg, const Putter& p) {
    if (p.err != 0) throw std::length_error(std::string("nl80211 message too large: ") + nl_geterror(p.err));
    return msg;
}

void put_channel(Putter& p, const Channel& ch) {
    p.u32(NL80211_ATTR_WIPHY_FREQ, static_cast<std::uint32_t>(ch.freq_mhz));
    p.u32(NL80211_ATTR_CHANNEL_WIDTH, static_cast<std::uint32_t>(ch.width));
    const int center = ch.center_freq1_mhz != 0 ? ch.center_freq1_mhz : ch.freq_mhz;
    p.u32(NL80211_ATTR_CENTER_FREQ1, static_cast<std::uint32_t>(center));
}

void put_ftm_params(Putter& p, const FtmParams& f) {
    p.flag(NL80211_PMSR_FTM_REQ_ATTR_ASAP, f.asap);
    if (f.preamble) p.u32(NL80211_PMSR_FTM_REQ_ATTR_PREAMBLE, static_cast<std::uint32_t>(*f.preamble));
    p.u8(NL80211_PMSR_FTM_REQ_ATTR_NUM_BURSTS_EXP, f.num_bursts_exp);
    p.u16(NL80211_PMSR_FTM_REQ_ATTR_BURST_PERIOD, f.burst_period_100ms);
    p.u8(NL80211_PMSR_FTM_REQ_ATTR_BURST_DURATION, f.burst_duration);
    p.u8(NL80211_PMSR_FTM_REQ_ATTR_FTMS_PER_BURST, f.ftms_per_burst);
    p.u8(NL80211_PMSR_FTM_REQ_ATTR_NUM_FTMR_RETRIES, f.num_ftmr_retries);
    p.flag(NL80211_PMSR_FTM_REQ_ATTR_REQUEST_LCI, f.request_lci);
    p.flag(NL80211_PMSR_FTM_REQ_ATTR_REQUEST_CIVICLOC, f.request_civicloc);
}

}  // namespace

NlMsg build_get_wiphy_dump(int family) {
    NlMsg msg = new_message(family, NL80211_CMD_GET_WIPHY, NLM_F_DUMP);
    Putter p{msg.get()};
    // Without the split flag, phys with many bands/channels no longer fit one message.
    p.flag(NL80211_ATTR_SPLIT_WIPHY_DUMP);
    return finish(std::move(msg), p);
}

NlMsg build_get_interface_dump(int family) {
    return new_message(family, NL80211_CMD_GET_INTERFACE, NLM_F_DUMP);
}

NlMsg build_new_monitor_interface(int family, std::uint32_t phy, const std::string& name,
                                  const MonitorFlags& flags) {
    NlMsg msg = new_message(family, NL80211_CMD_NEW_INTERFACE, 0);
    Putter p{msg.get()};
    p.u32(NL80211_ATTR_WIPHY, phy);
    p.str(NL80211_ATTR_IFNAME, name);
    p.u32(NL80211_ATTR_IFTYPE, NL80211_IFTYPE_MONITOR);
    nlattr* f = p.open(NL80211_ATTR_MNTR_FLAGS);
    p.flag(NL80211_MNTR_FLAG_FCSFAIL, flags.fcs_fail);
    p.flag(NL80211_MNTR_FLAG_PLCPFAIL, flags.plcp_fail);
    p.flag(NL80211_MNTR_FLAG_CONTROL, flags.control);
    p.flag(NL80211_MNTR_FLAG_OTHER_BSS, flags.other_bss);
    p.flag(NL80211_MNTR_FLAG_ACTIVE, flags.active);
    p.close(f);
    return finish(std::move(msg), p);
}

NlMsg build_del_interface(int family, std::uint32_t ifindex) {
    NlMsg msg = new_message(family, NL80211_CMD_DEL_INTERFACE, 0);
    Putter p{msg.get()};
    p.u32(NL80211_ATTR_IFINDEX, ifindex);
    return finish(std::move(msg), p);
}

NlMsg build_set_channel(int family, std::uint32_t ifindex, const Channel& channel) {
    NlMsg msg = new_message(family, NL80211_CMD_SET_WIPHY, 0);
    Putter p{msg.get()};
    p.u32(NL80211_ATTR_IFINDEX, ifindex);
    put_channel(p, channel);
    return finish(std::move(msg), p);
}

NlMsg build_pmsr_start(int family, const FtmRequest& request) {
    NlMsg msg = new_message(family, NL80211_CMD_PEER_MEASUREMENT_START, 0);
    Putter p{msg.get()};
    p.u32(NL80211_ATTR_IFINDEX, request.ifindex);
    if (request.timeout_ms) p.u32(NL80211_ATTR_TIMEOUT, *request.timeout_ms);
    nlattr* pmsr = p.open(NL80211_ATTR_PEER_MEASUREMENTS);
    nlattr* peers = p.open(NL80211_PMSR_ATTR_PEERS);
    int index = 1;  // the nesting index is meaningless to the kernel; count from 1 as it does
    for (const FtmPeer& peer : request.peers) {
        nlattr* n = p.open(index++);
        p.mac(NL80211_PMSR_PEER_ATTR_ADDR, peer.addr);
        nlattr* chan = p.open(NL80211_PMSR_PEER_ATTR_CHAN);
        put_channel(p, peer.channel);
        p.close(chan);
        nlattr* req = p.open(NL80211_PMSR_PEER_ATTR_REQ);
        nlattr* data = p.open(NL80211_PMSR_REQ_ATTR_DATA);
        nlattr* ftm = p.open(NL80211_PMSR_TYPE_FTM);
        put_ftm_params(p, peer.ftm);
        p.close(ftm);
        p.close(data);
        p.flag(NL80211_PMSR_REQ_ATTR_GET_AP_TSF, peer.get_ap_tsf);
        p.close(req);
        p.close(n);
    }
    p.close(peers);
    p.close(pmsr);
    return finish(std::move(msg), p);
}

namespace {

// The kernel's nl80211_pmsr_send_ftm_res: a failure carries only its reason.
void put_ftm_result(Putter& p, std::uint32_t status, const FtmResult& f) {
    if (status == NL80211_PMSR_STATUS_FAILURE) {
        p.opt_u(NL80211_PMSR_FTM_RESP_ATTR_FAIL_REASON, f.fail_reason);
        p.opt_u(NL80211_PMSR_FTM_RESP_ATTR_BUSY_RETRY_TIME, f.busy_retry_time_s);
        return;
    }
    p.opt_u(NL80211_PMSR_FTM_RESP_ATTR_BURST_INDEX, f.burst_index);
    p.opt_u(NL80211_PMSR_FTM_RESP_ATTR_NUM_FTMR_ATTEMPTS, f.num_ftmr_attempts);
    p.opt_u(NL80211_PMSR_FTM_RESP_ATTR_NUM_FTMR_SUCCESSES, f.num_ftmr_successes);
    // The kernel always puts these three (zero when the driver left them unset).
    p.u8(NL80211_PMSR_FTM_RESP_ATTR_NUM_BURSTS_EXP, f.num_bursts_exp.value_or(0));
    p.u8(NL80211_PMSR_FTM_RESP_ATTR_BURST_DURATION, f.burst_duration.value_or(0));
    p.u8(NL80211_PMSR_FTM_RESP_ATTR_FTMS_PER_BURST, f.ftms_per_burst.value_or(0));
    p.opt_u(NL80211_PMSR_FTM_RESP_ATTR_RSSI_AVG, f.rssi_avg_half_dbm);
    p.opt_u(NL80211_PMSR_FTM_RESP_ATTR_RSSI_SPREAD, f.rssi_spread_half_dbm);
    p.opt_u(NL80211_PMSR_FTM_RESP_ATTR_RTT_AVG, f.rtt_avg_ps);
    p.opt_u(NL80211_PMSR_FTM_RESP_ATTR_RTT_VARIANCE, f.rtt_variance_ps2);
    p.opt_u(NL80211_PMSR_FTM_RESP_ATTR_RTT_SPREAD, f.rtt_spread_ps);
    p.opt_u(NL80211_PMSR_FTM_RESP_ATTR_DIST_AVG, f.dist_avg_mm);
    p.opt_u(NL80211_PMSR_FTM_RESP_ATTR_DIST_VARIANCE, f.dist_variance_mm2);
    p.opt_u(NL80211_PMSR_FTM_RESP_ATTR_DIST_SPREAD, f.dist_spread_mm);
}

}  // namespace

NlMsg build_pmsr_result(int family, const PmsrResult& result) {
    NlMsg msg = new_message(family, NL80211_CMD_PEER_MEASUREMENT_RESULT, 0);
    Putter p{msg.get()};
    if (result.wiphy) p.u32(NL80211_ATTR_WIPHY, *result.wiphy);
    if (result.wdev) p.u64(NL80211_ATTR_WDEV, *result.wdev);
    if (result.cookie) p.u64(NL80211_ATTR_COOKIE, *result.cookie);
    nlattr* pmsr = p.open(NL80211_ATTR_PEER_MEASUREMENTS);
    nlattr* peers = p.open(NL80211_PMSR_ATTR_PEERS);
    int index = 1;
    for (const PmsrPeerResult& peer : result.peers) {
        nlattr* n = p.open(index++);
        p.mac(NL80211_PMSR_PEER_ATTR_ADDR, peer.addr);
        nlattr* resp = p.open(NL80211_PMSR_PEER_ATTR_RESP);
        p.u32(NL80211_PMSR_RESP_ATTR_STATUS, peer.status);
        p.u64(NL80211_PMSR_RESP_ATTR_HOST_TIME, peer.host_time_boottime_ns.value_or(0));
        if (peer.ap_tsf_us) p.u64(NL80211_PMSR_RESP_ATTR_AP_TSF, *peer.ap_tsf_us);
        p.flag(NL80211_PMSR_RESP_ATTR_FINAL, peer.final);
        nlattr* data = p.open(NL80211_PMSR_RESP_ATTR_DATA);
        nlattr* ftm = p.open(NL80211_PMSR_TYPE_FTM);
        put_ftm_result(p, peer.status, peer.ftm.value_or(FtmResult{}));
        p.close(ftm);
        p.close(data);
        p.close(resp);
        p.close(n);
    }
    p.close(peers);
    p.close(pmsr);
    return finish(std::move(msg), p);
}

}  // namespace seampos::drivers::wifi::nl80211
