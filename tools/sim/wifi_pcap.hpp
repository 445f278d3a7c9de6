// A pcap file of radiotap 802.11 frames with nanosecond timestamps, written
// through libpcap (magic 0xa1b23c4d, LINKTYPE_IEEE802_11_RADIOTAP = 127).
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>

struct pcap;
struct pcap_dumper;

namespace seampos::sim {

class PcapWriter {
public:
    explicit PcapWriter(const std::filesystem::path& file);  // throws std::runtime_error
    ~PcapWriter();
    PcapWriter(const PcapWriter&) = delete;
    PcapWriter& operator=(const PcapWriter&) = delete;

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

}  // namespace seampos::sim
