#include "drivers/wifi/pcap_file.hpp"

#include <pcap/pcap.h>

#include <string>
#include <string_view>

namespace seampos::drivers::wifi {

PcapReader::PcapReader(const std::filesystem::path& file) : file_(file) {
    char err[PCAP_ERRBUF_SIZE] = {};
    // libpcap scales every record to the precision asked for here (pcap and pcapng alike).
    pcap_ = pcap_open_offline_with_tstamp_precision(file.c_str(), PCAP_TSTAMP_PRECISION_NANO, err);
    if (pcap_ == nullptr) throw PcapError(file.string() + ": " + err);
    const int link = pcap_datalink(pcap_);
    if (link != DLT_IEEE802_11_RADIO) {
        pcap_close(pcap_);
        pcap_ = nullptr;
        throw PcapError(file.string() + ": link type " + std::to_string(link) +
                        ", expected 127 (IEEE 802.11 with radiotap)");
    }
    // A classic pcap's magic says ns (0xa1b23c4d) or us; pcapng keeps it per interface.
    nano_file_ = pcap_get_tstamp_precision(pcap_) == PCAP_TSTAMP_PRECISION_NANO;
}

PcapReader::~PcapReader() {
    if (pcap_ != nullptr) pcap_close(pcap_);
}

std::optional<PcapReader::View> PcapReader::next() {
    pcap_pkthdr* header = nullptr;
    const u_char* bytes = nullptr;
    const int rc = pcap_next_ex(pcap_, &header, &bytes);
    if (rc == PCAP_ERROR_BREAK) return std::nullopt;  // end of file
    // A record cut by the end of the file is what a writer killed mid-record leaves:
    // the complete records before it are kept (libpcap has no error code for it).
    if (rc == PCAP_ERROR && std::string_view(pcap_geterr(pcap_)).find("truncated") != std::string_view::npos) {
        truncated_tail_ = true;
        return std::nullopt;
    }
    if (rc != 1) {
        throw PcapError(file_.string() + ": record " + std::to_string(records_ + 1) + ": " +
                        pcap_geterr(pcap_));
    }
    ++records_;
    View v;
    // With nanosecond precision libpcap puts nanoseconds in tv_usec.
    v.t_ns = static_cast<std::int64_t>(header->ts.tv_sec) * 1'000'000'000 +
             static_cast<std::int64_t>(header->ts.tv_usec);
    v.original_length = header->len;
    v.data = std::span<const std::uint8_t>(bytes, header->caplen);
    return v;
}

std::vector<PcapRecord> read_pcap_file(const std::filesystem::path& file, bool* truncated_tail) {
    PcapReader reader(file);
    std::vector<PcapRecord> out;
    while (const auto v = reader.next()) {
        out.push_back({v->t_ns, v->original_length, std::vector<std::uint8_t>(v->data.begin(), v->data.end())});
    }
    if (truncated_tail != nullptr) *truncated_tail = reader.truncated_tail();
    return out;
}

}  // namespace seampos::drivers::wifi
