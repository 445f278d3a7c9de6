#include "drivers/wifi/nl80211_pcap.hpp"

#include <linux/netlink.h>
#include <pcap/pcap.h>

#include <memory>
#include <stdexcept>

#include "drivers/common/le_bytes.hpp"

namespace seampos::drivers::wifi::nl80211 {

namespace {

struct PcapCloser {
    void operator()(pcap* p) const { pcap_close(p); }
};

// One record's netlink message, or nothing when the cooked header is not netlink/genl.
std::optional<std::span<const std::uint8_t>> netlink_payload(std::span<const std::uint8_t> packet) {
    if (packet.size() < kCookedHeaderBytes + NLMSG_HDRLEN) return std::nullopt;
    if (be16(packet, 2) != kArphrdNetlink || be16(packet, 14) != NETLINK_GENERIC) return std::nullopt;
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
