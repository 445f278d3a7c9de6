// A pcap file with nanosecond timestamps (magic 0xa1b23c4d) of one link type,
// written through libpcap: the simulator's wifi.pcap (LINKTYPE_IEEE802_11_RADIOTAP
// 127) and the FTM results' ftm.pcap (LINKTYPE_NETLINK 253).
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>

struct pcap;
struct pcap_dumper;

namespace seampos::drivers {

inline constexpr int kLinktypeRadiotap = 127;  // LINKTYPE_IEEE802_11_RADIOTAP

class PcapFileWriter {
public:
    // Throws std::runtime_error naming the file.
    PcapFileWriter(const std::filesystem::path& file, int linktype);
    ~PcapFileWriter();
    PcapFileWriter(const PcapFileWriter&) = delete;
    PcapFileWriter& operator=(const PcapFileWriter&) = delete;

    // One record stamped t_ns (ns since the epoch of the clock the caller uses, >= 0).
    void write(std::int64_t t_ns, std::span<const std::uint8_t> frame);
    // Flushes and closes; returns the file's size in bytes. Also run by the destructor.
    std::uint64_t close();
    std::uint64_t records() const { return records_; }

private:
    pcap* pcap_ = nullptr;
    pcap_dumper* dumper_ = nullptr;
    std::filesystem::path file_;
    std::uint64_t records_ = 0;
};

}  // namespace seampos::drivers
