// Scan layouts from sysfs descriptions, and whole buffers decoded with them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "drivers/imu/iio_decode.hpp"
#include "drivers/imu/iio_files.hpp"

using namespace seampos::drivers::imu;

namespace {

void add_channel(IioFiles& f, const std::string& name, int en, unsigned index, const std::string& type) {
    f["scan_elements/in_" + name + "_en"] = std::to_string(en) + "\n";
    f["scan_elements/in_" + name + "_index"] = std::to_string(index) + "\n";
    f["scan_elements/in_" + name + "_type"] = type + "\n";
}

// As the kernel's bmi160 driver describes itself: gyro at scan indices 4-6, accel 7-9,
// timestamp 10, 16-bit little-endian, ±8 g and ±500 dps scales.
IioFiles bmi160() {
    IioFiles f;
    f["name"] = "bmi160\n";
    f["current_timestamp_clock"] = "monotonic\n";
    f["in_accel_scale"] = "0.002394\n";
    f["in_anglvel_scale"] = "0.000266\n";
    f["in_accel_sampling_frequency"] = "100.000000\n";
    const char* axes[] = {"x", "y", "z"};
    for (unsigned i = 0; i < 3; ++i) {
        add_channel(f, std::string("anglvel_") + axes[i], 1, 4 + i, "le:s16/16>>0");
        add_channel(f, std::string("accel_") + axes[i], 1, 7 + i, "le:s16/16>>0");
    }
    add_channel(f, "timestamp", 1, 10, "le:s64/64>>0");
    return f;
}

IioLayout layout_of(const IioFiles& f) {
    auto r = parse_iio_layout(f);
    EXPECT_TRUE(r.layout) << r.error;
    return r.layout.value_or(IioLayout{});
}

std::vector<std::uint8_t> bmi160_scan(std::int16_t gx, std::int16_t ax, std::int64_t t_ns) {
    std::vector<std::uint8_t> s(24, 0);
    const auto put16 = [&](std::size_t at, std::int16_t v) {
        s[at] = static_cast<std::uint8_t>(static_cast<std::uint16_t>(v) & 0xFF);
        s[at + 1] = static_cast<std::uint8_t>(static_cast<std::uint16_t>(v) >> 8);
    };
    put16(0, gx);
    put16(6, ax);
    put16(10, 4096);  // accel z
    for (int i = 0; i < 8; ++i) s[16 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(t_ns) >> (8 * i));
    return s;
}

}  // namespace

TEST(IioLayout, Bmi160OrderByIndexTimestampLastPadded) {
    const auto l = layout_of(bmi160());
    ASSERT_EQ(l.channels.size(), 7U);
    const char* names[] = {"anglvel_x", "anglvel_y", "anglvel_z", "accel_x", "accel_y", "accel_z", "timestamp"};
    const std::size_t offsets[] = {0, 2, 4, 6, 8, 10, 16};
    for (std::size_t i = 0; i < 7; ++i) {
        EXPECT_EQ(l.channels[i].name, names[i]);
        EXPECT_EQ(l.channels[i].byte_offset, offsets[i]) << names[i];
    }
    EXPECT_EQ(l.scan_bytes, 24U);
    EXPECT_EQ(l.device_name, "bmi160");
    ASSERT_TRUE(l.sampling_frequency_hz);
    EXPECT_DOUBLE_EQ(*l.sampling_frequency_hz, 100.0);
    EXPECT_DOUBLE_EQ(l.channels[3].scale, 0.002394);
    EXPECT_EQ(l.channels[3].kind, ChannelKind::Accel);
    EXPECT_EQ(l.channels[0].kind, ChannelKind::AnglVel);
}

TEST(IioLayout, DisabledChannelsTakeNoSpace) {
    auto f = bmi160();
    for (const char* a : {"x", "y", "z"}) f[std::string("scan_elements/in_anglvel_") + a + "_en"] = "0\n";
    const auto l = layout_of(f);
    ASSERT_EQ(l.channels.size(), 4U);
    EXPECT_EQ(l.channels[0].name, "accel_x");
    EXPECT_EQ(l.channels[0].byte_offset, 0U);
    EXPECT_EQ(l.channels[3].byte_offset, 8U);
    EXPECT_EQ(l.scan_bytes, 16U);
}

TEST(IioLayout, ElementsAlignToTheirStorageSize) {
    IioFiles f;
    f["current_timestamp_clock"] = "monotonic";
    add_channel(f, "temp", 1, 0, "le:u8/8>>0");
    add_channel(f, "pressure", 1, 1, "be:s24/32>>8");
    add_channel(f, "humidityrelative", 1, 2, "le:u16/16>>0");
    add_channel(f, "timestamp", 1, 3, "le:s64/64>>0");
    const auto l = layout_of(f);
    ASSERT_EQ(l.channels.size(), 4U);
    EXPECT_EQ(l.channels[0].byte_offset, 0U);
    EXPECT_EQ(l.channels[1].byte_offset, 4U);
    EXPECT_EQ(l.channels[2].byte_offset, 8U);
    EXPECT_EQ(l.channels[3].byte_offset, 16U);
    EXPECT_EQ(l.scan_bytes, 24U);
}

TEST(IioLayout, RepeatedElementAlignsAsOneBlock) {
    IioFiles f;
    f["current_timestamp_clock"] = "monotonic\n";
    add_channel(f, "temp", 1, 0, "le:s16/16>>0");
    add_channel(f, "rot_quaternion", 1, 1, "le:s32/32X4>>0");
    add_channel(f, "timestamp", 1, 2, "le:s64/64>>0");
    const auto l = layout_of(f);
    ASSERT_EQ(l.channels.size(), 3U);
    EXPECT_EQ(l.channels[1].byte_offset, 16U);  // ALIGN(2, 16)
    EXPECT_EQ(l.channels[2].byte_offset, 32U);
    EXPECT_EQ(l.scan_bytes, 48U);
}

TEST(IioLayout, PerChannelScaleAndOffsetOverrideShared) {
    auto f = bmi160();
    f["in_accel_z_scale"] = "0.001\n";
    f["in_accel_offset"] = "-10\n";
    const auto l = layout_of(f);
    EXPECT_DOUBLE_EQ(l.channels[5].scale, 0.001);
    EXPECT_DOUBLE_EQ(l.channels[4].scale, 0.002394);
    EXPECT_DOUBLE_EQ(l.channels[4].offset, -10.0);
    const auto s = decode_scan(l, bmi160_scan(0, 0, 5), "d");
    EXPECT_NEAR(s.accel_mps2[2], (4096 - 10) * 0.001, 1e-12);
}

TEST(IioLayout, RejectsInconsistentDescriptions) {
    const auto expect_error = [](IioFiles f, const char* what) {
        const auto r = parse_iio_layout(f);
        EXPECT_FALSE(r.layout) << what;
        EXPECT_FALSE(r.error.empty()) << what;
    };
    auto f = bmi160();
    f["scan_elements/in_timestamp_en"] = "0\n";
    expect_error(f, "no timestamp");
    f = bmi160();
    f["current_timestamp_clock"] = "realtime\n";
    expect_error(f, "realtime clock");
    f = bmi160();
    f.erase("current_timestamp_clock");
    expect_error(f, "default clock");
    f = bmi160();
    f.erase("in_anglvel_scale");
    expect_error(f, "no scale");
    f = bmi160();
    f["scan_elements/in_accel_y_index"] = "7\n";
    expect_error(f, "duplicate index");
    f = bmi160();
    f["scan_elements/in_accel_x_en"] = "yes\n";
    expect_error(f, "bad enable");
    f = bmi160();
    f.erase("scan_elements/in_accel_x_type");
    expect_error(f, "no type");
    f = bmi160();
    f["scan_elements/in_timestamp_type"] = "le:s32/32>>0\n";
    expect_error(f, "short timestamp");
    f = bmi160();
    f["in_accel_scale"] = "nan\n";
    expect_error(f, "nan scale");
}

TEST(IioDecode, ScalesRawCountsToSi) {
    const auto l = layout_of(bmi160());
    const auto s = decode_scan(l, bmi160_scan(-1000, 123, 1'000'000'123), "dev0");
    EXPECT_EQ(s.device, "dev0");
    EXPECT_EQ(seampos::hal::to_ns(s.t), 1'000'000'123);
    EXPECT_NEAR(s.gyro_radps[0], -1000 * 0.000266, 1e-12);
    EXPECT_NEAR(s.accel_mps2[0], 123 * 0.002394, 1e-12);
    EXPECT_NEAR(s.accel_mps2[2], 4096 * 0.002394, 1e-12);
    EXPECT_EQ(s.accel_mps2[1], 0.0);
}

TEST(IioDecode, MissingChannelsAreNan) {
    auto f = bmi160();
    for (const char* a : {"x", "y", "z"}) f[std::string("scan_elements/in_anglvel_") + a + "_en"] = "0\n";
    const auto l = layout_of(f);
    std::vector<std::uint8_t> scan(l.scan_bytes, 0);
    const auto s = decode_scan(l, scan, "d");
    EXPECT_TRUE(std::isnan(s.gyro_radps[0]));
    EXPECT_FALSE(std::isnan(s.accel_mps2[0]));
}

TEST(IioDecode, TruncatedTailAndBackwardsTimestampsAreCounted) {
    const auto l = layout_of(bmi160());
    std::vector<std::uint8_t> buf;
    for (const std::int64_t t : {100, 200, 150, 200, 300}) {
        const auto s = bmi160_scan(1, 2, t);
        buf.insert(buf.end(), s.begin(), s.end());
    }
    buf.resize(buf.size() - 5);  // the last scan is cut short
    IioDecodeStats stats;
    const auto out = decode_buffer(l, buf, "d", stats);
    ASSERT_EQ(out.size(), 2U);
    EXPECT_EQ(seampos::hal::to_ns(out[1].t), 200);
    EXPECT_EQ(stats.scans, 2U);
    EXPECT_EQ(stats.bad_scans, 2U);  // 150 and the second 200
    EXPECT_EQ(stats.truncated_bytes, 19U);
}

TEST(IioDecode, ReaderGivesTheSameSamplesForAnyChunking) {
    const auto l = layout_of(bmi160());
    std::vector<std::uint8_t> buf;
    for (std::int64_t k = 1; k <= 20; ++k) {
        const auto s = bmi160_scan(static_cast<std::int16_t>(k), static_cast<std::int16_t>(-k), k * 10'000'000);
        buf.insert(buf.end(), s.begin(), s.end());
    }
    IioDecodeStats whole;
    const auto expected = decode_buffer(l, buf, "d", whole);
    for (const std::size_t chunk : {1U, 7U, 24U, 100U}) {
        IioScanReader reader(l, "d");
        std::vector<seampos::hal::ImuSample> got;
        for (std::size_t at = 0; at < buf.size(); at += chunk) {
            const auto part = reader.feed(std::span(buf).subspan(at, std::min(chunk, buf.size() - at)));
            got.insert(got.end(), part.begin(), part.end());
        }
        reader.finish();
        ASSERT_EQ(got.size(), expected.size()) << chunk;
        for (std::size_t i = 0; i < got.size(); ++i) {
            EXPECT_EQ(got[i].t, expected[i].t);
            EXPECT_EQ(got[i].gyro_radps[0], expected[i].gyro_radps[0]);
        }
        EXPECT_EQ(reader.stats().truncated_bytes, 0U);
    }
}

TEST(IioReads, RowsRoundTripAndJunkIsRejected) {
    const IioRead r{123456789, 240};
    EXPECT_EQ(format_iio_read(r), "123456789,240");
    EXPECT_EQ(parse_iio_read("123456789,240\r"), r);
    for (const char* bad : {"", "t_read_ns,bytes", "1,", ",2", "1,-2", "1,2,3", "+1,2"}) {
        EXPECT_FALSE(parse_iio_read(bad)) << bad;
    }
}
