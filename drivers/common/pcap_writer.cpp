#include "drivers/common/pcap_writer.hpp"

#include <pcap/pcap.h>

#include <stdexcept>
#include <string>

namespace seampos::drivers {

PcapFileWriter::PcapFileWriter(const std::filesystem::path& file, int linktype) : file_(file) {
    pcap_ = pcap_open_dead_with_tstamp_precision(linktype, 65535, PCAP_TSTAMP_PRECISION_NANO);
    if (pcap_ == nullptr) throw std::runtime_error("pcap_open_dead failed");
    dumper_ = pcap_dump_open(pcap_, file.c_str());
    if (dumper_ == nullptr) {
        const std::string why = pcap_geterr(pcap_);
        pcap_close(pcap_);
        pcap_ = nullptr;
        throw std::runtime_error(file.string() + ": " + why);
    }
}

PcapFileWriter::~PcapFileWriter() {
    try {
        close();
    } catch (...) {  // a destructor must not throw; close() is called explicitly where it matters
    }
}

void PcapFileWriter::write(std::int64_t t_ns, std::span<const std::uint8_t> frame) {
    if (dumper_ == nullptr) throw std::logic_error("PcapFileWriter::write after close");
    if (t_ns < 0) throw std::invalid_argument("pcap record time before the epoch");
    pcap_pkthdr header{};
    // With nanosecond precision libpcap stores tv_usec as nanoseconds.
    header.ts.tv_sec = static_cast<time_t>(t_ns / 1'000'000'000);
    header.ts.tv_usec = static_cast<suseconds_t>(t_ns % 1'000'000'000);
    header.caplen = static_cast<bpf_u_int32>(frame.size());
    header.len = header.caplen;
    pcap_dump(reinterpret_cast<u_char*>(dumper_), &header, frame.data());
    ++records_;
}

std::uint64_t PcapFileWriter::close() {
    if (dumper_ != nullptr) {
        const bool flushed = pcap_dump_flush(dumper_) == 0;
        pcap_dump_close(dumper_);
        dumper_ = nullptr;
        pcap_close(pcap_);
        pcap_ = nullptr;
        if (!flushed) throw std::runtime_error(file_.string() + ": write failed");
    }
    std::error_code ec;
    const auto size = std::filesystem::file_size(file_, ec);
    return ec ? 0 : static_cast<std::uint64_t>(size);
}

}  // namespace seampos::drivers
