#include "drivers/wifi/nl80211_pcap.hpp"

#include <linux/genetlink.h>
#include <linux/netlink.h>
#include <netlink/attr.h>
#include <netlink/genl/genl.h>
#include <pcap/pcap.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <stdexcept>

namespace seampos::drivers::wifi::nl80211 {

NlMsg build_family_announcement(int family, std::uint32_t mlme_group) {
    NlMsg msg(nlmsg_alloc());
    if (!msg) throw std::bad_alloc();
    genlmsg_put(msg.get(), 0, 0, GENL_ID_CTRL, 0, 0, CTRL_CMD_NEWFAMILY, 2);
    int err = nla_put_string(msg.get(), CTRL_ATTR_FAMILY_NAME, "nl80211");
    err = err ? err : nla_put_u16(msg.get(), CTRL_ATTR_FAMILY_ID, static_cast<std::uint16_t>(family));
    nlattr* groups = err ? nullptr : nla_nest_start(msg.get(), CTRL_ATTR_MCAST_GROUPS);
    nlattr* g = groups ? nla_nest_start(msg.get(), 1) : nullptr;
    if (g != nullptr) {
        err = nla_put_u32(msg.get(), CTRL_ATTR_MCAST_GRP_ID, mlme_group);
        err = err ? err : nla_put_string(msg.get(), CTRL_ATTR_MCAST_GRP_NAME, "mlme");
        nla_nest_end(msg.get(), g);
        nla_nest_end(msg.get(), groups);
    }
    if (err != 0 || g == nullptr) throw std::bad_alloc();
    return msg;
}

std::optional<int> parse_family_announcement(std::span<const std::uint8_t> message) {
    NlMsg msg = message_from_bytes(message);
    if (!msg) return std::nullopt;
    nlmsghdr* nlh = nlmsg_hdr(msg.get());
    if (nlh->nlmsg_type != GENL_ID_CTRL || !genlmsg_valid_hdr(nlh, 0)) return std::nullopt;
    const auto* g = static_cast<const genlmsghdr*>(nlmsg_data(nlh));
    if (g->cmd != CTRL_CMD_NEWFAMILY) return std::nullopt;
    nla_policy pol[CTRL_ATTR_MAX + 1] = {};
    pol[CTRL_ATTR_FAMILY_ID].type = NLA_U16;
    pol[CTRL_ATTR_FAMILY_NAME].type = NLA_STRING;
    nlattr* tb[CTRL_ATTR_MAX + 1] = {};
    if (genlmsg_parse(nlh, 0, tb, CTRL_ATTR_MAX, pol) != 0) return std::nullopt;
    if (tb[CTRL_ATTR_FAMILY_ID] == nullptr || tb[CTRL_ATTR_FAMILY_NAME] == nullptr) return std::nullopt;
    if (std::strcmp(nla_get_string(tb[CTRL_ATTR_FAMILY_NAME]), "nl80211") != 0) return std::nullopt;
    return nla_get_u16(tb[CTRL_ATTR_FAMILY_ID]);
}

std::vector<std::uint8_t> ftm_pcap_packet(std::span<const std::uint8_t> message) {
    // pkttype 4 = PACKET_OUTGOING (the kernel sent it, nlmon's view of kernel-to-user
    // messages), hatype 824, no link-layer address, protocol NETLINK_GENERIC; big-endian.
    constexpr std::array<std::uint8_t, kCookedHeaderBytes> kHead{
        0, 4, kArphrdNetlink >> 8, kArphrdNetlink & 0xff, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, NETLINK_GENERIC};
    std::vector<std::uint8_t> out(kHead.size() + message.size());
    std::copy(kHead.begin(), kHead.end(), out.begin());
    std::copy(message.begin(), message.end(), out.begin() + static_cast<std::ptrdiff_t>(kHead.size()));
    return out;
}

namespace {

struct PcapCloser {
    void operator()(pcap* p) const { pcap_close(p); }
};

// One record's netlink message, or nothing when the cooked header is not netlink/genl.
std::optional<std::span<const std::uint8_t>> netlink_payload(std::span<const std::uint8_t> packet) {
    if (packet.size() < kCookedHeaderBytes + NLMSG_HDRLEN) return std::nullopt;
    const auto be16 = [&](std::size_t at) { return static_cast<std::uint16_t>((packet[at] << 8) | packet[at + 1]); };
    if (be16(2) != kArphrdNetlink || be16(14) != NETLINK_GENERIC) return std::nullopt;
    return packet.subspan(kCookedHeaderBytes);
}

}  // namespace

std::vector<hal::WifiRange> read_ftm_pcap(const std::filesystem::path& file, const std::string& device,
                                          FtmPcapCounters& counters) {
    char err[PCAP_ERRBUF_SIZE] = {};
    std::unique_ptr<pcap, PcapCloser> p(
        pcap_open_offline_with_tstamp_precision(file.c_str(), PCAP_TSTAMP_PRECISION_NANO, err));
    if (!p) throw std::runtime_error("cannot read " + file.string() + ": " + err);
    if (pcap_datalink(p.get()) != kLinktypeNetlink) {
        throw std::runtime_error(file.string() + ": not a netlink pcap (linktype " +
                                 std::to_string(pcap_datalink(p.get())) + ", want 253)");
    }
    std::vector<hal::WifiRange> out;
    std::optional<int> family;
    pcap_pkthdr* h = nullptr;
    const u_char* data = nullptr;
    while (pcap_next_ex(p.get(), &h, &data) == 1) {
        ++counters.records;
        const auto payload = netlink_payload({data, h->caplen});
        if (!payload) { ++counters.bad_records; continue; }
        if (auto f = parse_family_announcement(*payload)) { family = *f; continue; }
        const auto result = family ? parse_pmsr_result(*payload, *family) : std::nullopt;
        if (!result) { ++counters.bad_records; continue; }
        ++counters.results;
        const auto t = hal::mono_from_ns(static_cast<std::int64_t>(h->ts.tv_sec) * hal::kNsPerSecond + h->ts.tv_usec);
        for (const auto& peer : result->peers) {
            if (auto r = to_wifi_range(peer, device, t)) { out.push_back(std::move(*r)); ++counters.ranges; }
            else ++counters.failed_peers;
        }
    }
    return out;
}

}  // namespace seampos::drivers::wifi::nl80211
