// The pure half of ftm.pcap (nl80211_pcap.hpp): the generic-netlink
// controller's family announcement that opens the file, and the cooked-header
// framing of each record. No libpcap here, so the nl80211 fuzzer links none.
#include <linux/genetlink.h>
#include <linux/netlink.h>
#include <netlink/attr.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <new>

#include "drivers/wifi/nl80211_pcap.hpp"

namespace seampos::drivers::wifi::nl80211 {

NlMsg build_family_announcement(int family, std::uint32_t mlme_group) {
    NlMsg msg(nlmsg_alloc());
    if (!msg) throw std::bad_alloc();
    if (!put_genl_header(msg.get(), 0, 0, GENL_ID_CTRL, 0, CTRL_CMD_NEWFAMILY, 2)) throw std::bad_alloc();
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
    const genlmsghdr* g = nlh->nlmsg_type == GENL_ID_CTRL ? genl_header(nlh) : nullptr;
    if (g == nullptr || g->cmd != CTRL_CMD_NEWFAMILY) return std::nullopt;
    nla_policy pol[CTRL_ATTR_MAX + 1] = {};
    pol[CTRL_ATTR_FAMILY_ID].type = NLA_U16;
    pol[CTRL_ATTR_FAMILY_NAME].type = NLA_STRING;
    nlattr* tb[CTRL_ATTR_MAX + 1] = {};
    if (parse_genl_attrs(nlh, tb, CTRL_ATTR_MAX, pol) != 0) return std::nullopt;
    if (tb[CTRL_ATTR_FAMILY_ID] == nullptr || tb[CTRL_ATTR_FAMILY_NAME] == nullptr) return std::nullopt;
    if (std::strcmp(nla_get_string(tb[CTRL_ATTR_FAMILY_NAME]), "nl80211") != 0) return std::nullopt;
    return nla_get_u16(tb[CTRL_ATTR_FAMILY_ID]);
}

std::vector<std::uint8_t> ftm_pcap_packet(std::span<const std::uint8_t> message) {
    // pkttype 4 = PACKET_OUTGOING (the kernel sent it, nlmon's view of kernel-to-user
    // messages), hatype 824, no link-layer address, protocol NETLINK_GENERIC; big-endian.
    constexpr std::array<std::uint8_t, kCookedHeaderBytes> kHead{
        0, 4, kArphrdNetlink >> 8, kArphrdNetlink & 0xff, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, NETLINK_GENERIC};
    // Byte by byte: the block copies made GCC 12 at -O3 report false
    // -Wnull-dereference / -Warray-bounds on the memmove it inlines.
    std::vector<std::uint8_t> out;
    out.reserve(kHead.size() + message.size());
    for (const std::uint8_t b : kHead) out.push_back(b);
    for (const std::uint8_t b : message) out.push_back(b);
    return out;
}

}  // namespace seampos::drivers::wifi::nl80211
