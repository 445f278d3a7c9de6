// NmeaStreamDecoder: framing over arbitrary read boundaries, raw tap, overlong
// lines, counters, device name on emitted measurements.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "framed.hpp"
#include "drivers/gnss/nmea_stream.hpp"

namespace seampos::drivers::gnss {
namespace {

using test::framed;

struct Sink final : hal::MeasurementSink {
    void on_measurement(const hal::Measurement& m) override { got.push_back(m); }
    std::vector<hal::Measurement> got;
};

struct Tap final : hal::RawTap {
    void on_raw(std::string_view device, std::string_view stream, hal::MonoTime t,
                std::span<const char> bytes) override {
        lines.emplace_back(bytes.begin(), bytes.end());
        devices.emplace_back(device);
        streams.emplace_back(stream);
        times.push_back(hal::to_ns(t));
    }
    std::vector<std::string> lines, devices, streams;
    std::vector<std::int64_t> times;
};

std::map<std::string, std::uint64_t> as_map(const hal::Counters& c) {
    std::map<std::string, std::uint64_t> out;
    for (const auto& entry : c) out.emplace(entry.name, entry.value);
    return out;
}

const std::string kRmc1 = framed("GPRMC,093802,A,5213.1439,N,02100.6511,E,000.0,226.0,160305,004.2,E,D");
const std::string kGga1 = framed("GPGGA,093802,5213.1439,N,02100.6511,E,2,10,0.9,137.2,M,36.2,M,,");
const std::string kRmc2 = framed("GPRMC,093803,A,5213.1439,N,02100.6511,E,000.0,226.0,160305,004.2,E,D");

TEST(NmeaStream, FramesAcrossReadsTapsAndEmits) {
    Sink sink;
    Tap tap;
    NmeaStreamDecoder dec("gps0", sink);
    const std::string bytes = kRmc1 + "\r\n" + kGga1 + "\r\n" + kRmc2 + "\r\n";
    // One byte per read: framing must not depend on read boundaries.
    for (std::size_t i = 0; i < bytes.size(); ++i) {
        dec.push_bytes(std::span<const char>(bytes.data() + i, 1), hal::mono_from_ns(1000 + static_cast<std::int64_t>(i)), &tap);
    }
    ASSERT_EQ(tap.lines.size(), 3U);
    EXPECT_EQ(tap.lines[0], kRmc1);  // without CR/LF
    EXPECT_EQ(tap.streams[0], kNmeaStream);
    EXPECT_EQ(tap.devices[0], "gps0");
    EXPECT_EQ(tap.times[0], 1000 + static_cast<std::int64_t>(kRmc1.size()) + 1);  // the LF's read
    ASSERT_EQ(sink.got.size(), 1U);
    const auto& fix = std::get<hal::GnssFix>(sink.got[0]);
    EXPECT_EQ(fix.device, "gps0");
    EXPECT_EQ(fix.mode, hal::FixMode::Fix3D);
    dec.flush(hal::mono_from_ns(0));
    EXPECT_EQ(sink.got.size(), 2U);
    const auto c = as_map(dec.counter_list());
    EXPECT_EQ(c.at("lines"), 3U);
    EXPECT_EQ(c.at("sentences_ok"), 3U);
    EXPECT_EQ(c.at("fixes"), 2U);
    EXPECT_EQ(dec.counters().fixes, 2U);
}

TEST(NmeaStream, OverlongLineDroppedUntilNextLf) {
    Sink sink;
    NmeaStreamOptions opts;
    opts.max_line_bytes = 100;
    NmeaStreamDecoder dec("gps0", sink, opts);
    const std::string junk(250, 'x');
    const std::string bytes = junk + kRmc1 + "\n" + kGga1 + "\n";
    dec.push_bytes(std::span<const char>(bytes.data(), bytes.size()), hal::mono_from_ns(0), nullptr);
    const auto c = as_map(dec.counter_list());
    EXPECT_EQ(c.at("dropped_overlong"), 1U);  // the RMC glued to the junk went with it
    EXPECT_EQ(c.at("sentences_ok"), 1U);
    EXPECT_EQ(c.at("lines"), 2U);
    dec.push_line(std::string(150, 'y'), hal::mono_from_ns(0));
    EXPECT_EQ(dec.counters().dropped_overlong, 2U);
}

TEST(NmeaStream, CountsEveryDropReason) {
    Sink sink;
    NmeaStreamDecoder dec("gps0", sink);
    const hal::MonoTime t = hal::mono_from_ns(0);
    dec.push_line("$GPGGA,093802,5213.1439,N,02100.6511,E,2,10,0.9,137.2,M,36.2,M,,", t);
    std::string bad = kGga1;
    bad[8] = '8';
    dec.push_line(bad, t);
    dec.push_line(framed("PGRME,1.7,M,2.4,M,3.0,M"), t);
    dec.push_line(framed("GPGGA,99xx02,5213.1439,N,02100.6511,E,2,10,0.9,137.2,M,36.2,M,,"), t);
    dec.push_line("+ 6: 28 (.....)", t);
    dec.push_line("", t);
    dec.push_line("\x01\x02r" + kRmc1 + "\r", t);  // garbage prefix: still decoded
    const auto c = as_map(dec.counter_list());
    EXPECT_EQ(c.at("lines"), 7U);
    EXPECT_EQ(c.at("dropped_no_checksum"), 1U);
    EXPECT_EQ(c.at("dropped_bad_checksum"), 1U);
    EXPECT_EQ(c.at("ignored_unsupported"), 1U);
    EXPECT_EQ(c.at("dropped_malformed"), 1U);
    EXPECT_EQ(c.at("dropped_not_nmea"), 1U);
    EXPECT_EQ(c.at("sentences_ok"), 1U);
}

TEST(NmeaStream, ResetFramingDropsPartialLine) {
    Sink sink;
    Tap tap;
    NmeaStreamDecoder dec("gps0", sink);
    const std::string half = kRmc1.substr(0, 20);
    dec.push_bytes(std::span<const char>(half.data(), half.size()), hal::mono_from_ns(0), &tap);
    dec.reset_framing();
    const std::string rest = kGga1 + "\n";
    dec.push_bytes(std::span<const char>(rest.data(), rest.size()), hal::mono_from_ns(0), &tap);
    ASSERT_EQ(tap.lines.size(), 1U);
    EXPECT_EQ(tap.lines[0], kGga1);
    EXPECT_EQ(dec.counters().sentences_ok, 1U);
}

}  // namespace
}  // namespace seampos::drivers::gnss
