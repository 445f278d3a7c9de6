// libFuzzer target: arbitrary bytes through the NMEA stream decoder (framing,
// checksum, field decoding, epoch assembly). Must never crash or leak.
#include <cstddef>
#include <cstdint>
#include <span>

#include "drivers/gnss/nmea_stream.hpp"

namespace {
class NullSink final : public seampos::hal::MeasurementSink {
public:
    void on_measurement(const seampos::hal::Measurement&) override {}
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    NullSink sink;
    seampos::drivers::gnss::NmeaStreamOptions opts;
    opts.max_line_bytes = 200;
    seampos::drivers::gnss::NmeaStreamDecoder dec("fuzz", sink, opts);
    const std::span<const char> bytes(reinterpret_cast<const char*>(data), size);
    // Two chunks so a line split across reads is exercised too.
    const std::size_t half = size / 2;
    dec.push_bytes(bytes.first(half), seampos::hal::MonoTime{}, nullptr);
    dec.push_bytes(bytes.subspan(half), seampos::hal::MonoTime{}, nullptr);
    dec.flush(seampos::hal::MonoTime{});
    return 0;
}
