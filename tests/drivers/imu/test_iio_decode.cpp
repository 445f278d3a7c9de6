// IIO scan element types and the decoding of raw values and scans.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "drivers/imu/iio_decode.hpp"

using namespace seampos::drivers::imu;

TEST(IioScanType, ParsesKernelTypeStrings) {
    const auto t = parse_scan_type("le:s16/16>>0\n");
    ASSERT_TRUE(t);
    EXPECT_FALSE(t->big_endian);
    EXPECT_TRUE(t->is_signed);
    EXPECT_EQ(t->real_bits, 16U);
    EXPECT_EQ(t->storage_bits, 16U);
    EXPECT_EQ(t->repeat, 1U);
    EXPECT_EQ(t->shift, 0U);

    const auto u = parse_scan_type("be:u12/16>>4");
    ASSERT_TRUE(u);
    EXPECT_TRUE(u->big_endian);
    EXPECT_FALSE(u->is_signed);
    EXPECT_EQ(u->real_bits, 12U);
    EXPECT_EQ(u->shift, 4U);

    const auto r = parse_scan_type("le:s32/32X4>>0");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->repeat, 4U);
    EXPECT_EQ(storage_bytes(*r), 16U);
}

TEST(IioScanType, FormatRoundTrips) {
    for (const char* s : {"le:s16/16>>0", "be:u12/16>>4", "le:s64/64>>0", "le:s32/32X4>>0", "be:s24/32>>8"}) {
        const auto t = parse_scan_type(s);
        ASSERT_TRUE(t) << s;
        EXPECT_EQ(format_scan_type(*t), s);
    }
}

TEST(IioScanType, RejectsMalformedAndUndecodable) {
    for (const char* s : {"", "xe:s16/16>>0", "le:f16/16>>0", "le:s16/16", "le:s16/12>>0", "le:s17/24>>0",
                          "le:s12/16>>5", "le:s0/16>>0", "le:s16/16X0>>0", "le:s16/16>>0 junk",
                          "le:s16/16>>0\n\n", "le:s-1/16>>0", "le:s16/128>>0", "le:s16/16X65>>0"}) {
        EXPECT_FALSE(parse_scan_type(s)) << "'" << s << "'";
    }
}

namespace {

IioChannel channel(const char* type, std::size_t offset) {
    IioChannel ch;
    // Filled, not copied from a literal: GCC 12 at -O3 reports a false
    // -Wrestrict on assigning a short literal to a std::string (GCC bug 105651).
    ch.name.assign(1, 'c');
    ch.type = *parse_scan_type(type);
    ch.byte_offset = offset;
    return ch;
}

}  // namespace

TEST(IioRawValue, EndiannessSignAndShift) {
    const std::vector<std::uint8_t> scan = {0x34, 0x12, 0xFE, 0xFF, 0xAB, 0xC0, 0x00, 0x00};
    EXPECT_EQ(raw_value(channel("le:s16/16>>0", 0), scan), 0x1234);
    EXPECT_EQ(raw_value(channel("be:u16/16>>0", 0), scan), 0x3412);
    EXPECT_EQ(raw_value(channel("le:s16/16>>0", 2), scan), -2);
    EXPECT_EQ(raw_value(channel("le:u16/16>>0", 2), scan), 0xFFFE);
    // 0xABC0 big-endian, 12 bits above a 4-bit shift: 0xABC, negative as s12.
    EXPECT_EQ(raw_value(channel("be:u12/16>>4", 4), scan), 0xABC);
    EXPECT_EQ(raw_value(channel("be:s12/16>>4", 4), scan), 0xABC - 0x1000);
    EXPECT_EQ(raw_value(channel("le:s32/32>>0", 0), scan), static_cast<std::int32_t>(0xFFFE1234U));
}

TEST(IioRawValue, RepeatElementsAndBounds) {
    const std::vector<std::uint8_t> scan = {1, 0, 2, 0, 3, 0};
    const auto ch = channel("le:s16/16X3>>0", 0);
    EXPECT_EQ(raw_value(ch, scan, 0), 1);
    EXPECT_EQ(raw_value(ch, scan, 1), 2);
    EXPECT_EQ(raw_value(ch, scan, 2), 3);
    EXPECT_EQ(raw_value(ch, scan, 3), 0);  // past the repeat count
    EXPECT_EQ(raw_value(channel("le:s16/16>>0", 5), scan), 0);  // past the scan
}

TEST(IioRawValue, PutIsTheInverse) {
    for (const char* type : {"le:s16/16>>0", "be:s16/16>>0", "be:s12/16>>4", "le:u10/16>>6", "le:s64/64>>0"}) {
        const auto ch = channel(type, 0);
        const auto t = *parse_scan_type(type);
        const std::int64_t lo = t.is_signed ? -(std::int64_t{1} << (std::min(t.real_bits, 63U) - 1)) : 0;
        for (const std::int64_t v : {lo, lo + 1, std::int64_t{0}, std::int64_t{5}, std::int64_t{300}}) {
            std::vector<std::uint8_t> scan(8, 0);
            put_raw_value(ch, v, scan);
            EXPECT_EQ(raw_value(ch, scan), v) << type << " " << v;
        }
    }
}
