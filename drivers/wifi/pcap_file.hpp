// Reading a wifi.pcap recording (or any pcap/pcapng of radiotap frames) through
// libpcap, with nanosecond timestamps whatever precision the file has.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <stdexcept>
#include <vector>

struct pcap;

namespace seampos::drivers::wifi {

// LINKTYPE_IEEE802_11_RADIOTAP.
inline constexpr int kLinkTypeRadiotap = 127;

class PcapError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct PcapRecord {
    std::int64_t t_ns = 0;             // record time, ns since the file's clock epoch
    std::uint32_t original_length = 0;  // bytes on the air (> data.size() when cut by the snap length)
    std::vector<std::uint8_t> data;
};

class PcapReader {
public:
    // Throws PcapError when the file cannot be opened or is not radiotap (link type 127).
    explicit PcapReader(const std::filesystem::path& file);
    ~PcapReader();
    PcapReader(const PcapReader&) = delete;
    PcapReader& operator=(const PcapReader&) = delete;

    // The next record, or nothing at the end of the file. A file that ends inside a
    // record ends there (truncated_tail() then says so); any other damage throws
    // PcapError naming the record number.
    struct View {
        std::int64_t t_ns = 0;
        std::uint32_t original_length = 0;
        std::span<const std::uint8_t> data;  // valid until the next call
    };
    std::optional<View> next();
    std::uint64_t records_read() const { return records_; }
    bool nanosecond_file() const { return nano_file_; }
    bool truncated_tail() const { return truncated_tail_; }

private:
    pcap* pcap_ = nullptr;
    std::filesystem::path file_;
    std::uint64_t records_ = 0;
    bool nano_file_ = false;
    bool truncated_tail_ = false;
};

// All complete records of a file, in file order; `truncated_tail`, when given, is
// set when the file ends inside a record.
std::vector<PcapRecord> read_pcap_file(const std::filesystem::path& file, bool* truncated_tail = nullptr);

}  // namespace seampos::drivers::wifi
