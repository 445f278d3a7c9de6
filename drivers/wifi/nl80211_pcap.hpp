// The ftm.pcap recording stream: nl80211 peer-measurement results exactly as
// the kernel sent them, in a pcap file of LINKTYPE_NETLINK (253) as nlmon +
// libpcap would capture them (a 16-byte Linux cooked header, then the netlink
// message in host byte order), nanosecond timestamps on the device's
// CLOCK_MONOTONIC. The first record is the generic-netlink controller's
// NEWFAMILY message for nl80211, so readers (seampos replay, tshark) learn the
// family id that the result messages carry. Layout: docs/nl80211.md.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "drivers/common/pcap_writer.hpp"
#include "drivers/wifi/nl80211_msg.hpp"

struct pcap;
struct pcap_dumper;

namespace seampos::drivers::wifi::nl80211 {

inline constexpr int kLinktypeNetlink = 253;
inline constexpr std::uint16_t kArphrdNetlink = 824;
inline constexpr std::size_t kCookedHeaderBytes = 16;

// CTRL_CMD_NEWFAMILY (family GENL_ID_CTRL) naming `family` "nl80211", with its
// "mlme" multicast group: what the controller answers a GETFAMILY with.
NlMsg build_family_announcement(int family, std::uint32_t mlme_group = 5);
// The nl80211 family id a controller message announces, if it is one for nl80211.
std::optional<int> parse_family_announcement(std::span<const std::uint8_t> message);

// One pcap packet: the cooked header (pkttype 4 "outgoing" = sent by the kernel,
// hatype 824, protocol NETLINK_GENERIC, all big-endian) then the message.
std::vector<std::uint8_t> ftm_pcap_packet(std::span<const std::uint8_t> message);

class FtmPcapWriter {
public:
    explicit FtmPcapWriter(const std::filesystem::path& file)  // throws std::runtime_error
        : file_(file, kLinktypeNetlink) {}
    // One netlink message received at t_mono_ns (>= 0).
    void write(std::int64_t t_mono_ns, std::span<const std::uint8_t> message) {
        file_.write(t_mono_ns, ftm_pcap_packet(message));
    }
    void close() { file_.close(); }

private:
    PcapFileWriter file_;
};

struct FtmPcapCounters {
    std::uint64_t records = 0;
    std::uint64_t results = 0;      // PEER_MEASUREMENT_RESULT messages parsed
    std::uint64_t ranges = 0;       // successful peers turned into WifiRange
    std::uint64_t failed_peers = 0; // peers with a non-success status or no distance/RTT
    std::uint64_t bad_records = 0;  // not cooked netlink, not parseable, before the family is known
};

// Reads a whole ftm.pcap into ranges with their recorded receive times. Throws
// std::runtime_error when the file is not a pcap of linktype 253.
std::vector<hal::WifiRange> read_ftm_pcap(const std::filesystem::path& file, const std::string& device,
                                          FtmPcapCounters& counters);

}  // namespace seampos::drivers::wifi::nl80211
