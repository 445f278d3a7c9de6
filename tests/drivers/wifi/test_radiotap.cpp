// Radiotap walker and decoder: the radiotap-library's own test vectors (each
// .bin against the .out its `parse` tool prints), plus crafted headers for the
// fields and error paths the vectors do not cover.
#include <gtest/gtest.h>

#include <cstdarg>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "drivers/wifi/radiotap.hpp"
#include "support/shared_data.hpp"

namespace {

using namespace seampos::drivers::wifi;
using Bytes = std::vector<std::uint8_t>;

Bytes slurp(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string slurp_text(const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

__attribute__((format(printf, 1, 2))) std::string fmt(const char* f, ...) {
    char buf[128];
    std::va_list ap;
    va_start(ap, f);
    std::vsnprintf(buf, sizeof buf, f, ap);
    va_end(ap);
    return buf;
}

std::uint64_t le(std::span<const std::uint8_t> d, std::size_t n) {
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(d[i]) << (8 * i);
    return v;
}

// The radiotap-library check/parse.c registers vendor namespace 00:00:00/0 with
// 4-byte fields at bits 0 and 52; with --fcshdr bit 14 is a 4-byte, 4-aligned FCS.
const std::vector<FieldLayout>& test_vendor_fields() {
    static const std::vector<FieldLayout> f = [] {
        std::vector<FieldLayout> v(53);
        v[0] = {1, 4};
        v[52] = {1, 4};
        return v;
    }();
    return f;
}

std::string radiotap_ns_line(const RadiotapField& f, bool fcshdr) {
    const auto d = f.data;
    switch (f.bit) {
        case kRtTsft: return fmt("\tTSFT: %llu\n", static_cast<unsigned long long>(le(d, 8)));
        case kRtFlags: return fmt("\tflags: %02x\n", d[0]);
        case kRtRate: return fmt("\trate: %lf\n", d[0] / 2.0);
        case kRtRxFlags:
            if (fcshdr) return fmt("\tFCS in header: %.8x\n", static_cast<unsigned>(le(d, 4)));
            return fmt("\tRX flags: %#.4x\n", static_cast<unsigned>(le(d, 2)));
        default: return f.bit <= kRtDataRetries ? "" : "\tBOGUS DATA\n";
    }
}

std::string vendor_blob_lines(const RadiotapField& f) {
    const auto d = f.data;
    std::string out = fmt("\tvendor NS (%.2x-%.2x-%.2x:%d, %d bytes)\n", d[0], d[1], d[2], d[3],
                          static_cast<int>(d.size()) - 6);
    for (std::size_t i = 6; i < d.size(); ++i) out += (i % 8 == 6 ? "\t\t" : " ") + fmt("%.2x", d[i]);
    return out + "\n";
}

// What radiotap-library's parse tool prints, produced from our walker.
std::string parse_tool_output(const Bytes& bin, bool fcshdr) {
    const VendorNamespaceLayout vns{{0, 0, 0}, 0, test_vendor_fields()};
    const FieldOverride fcs{kRtRxFlags, {4, 4}};
    RadiotapWalkOptions opt;
    opt.vendor_namespaces = {&vns, 1};
    if (fcshdr) opt.overrides = {&fcs, 1};
    RadiotapWalker w(bin, opt);
    if (w.length() == 0) return "malformed radiotap header (init returns -22)\n";
    std::string out;
    while (const auto f = w.next()) {
        if (f->is_vendor_blob) out += vendor_blob_lines(*f);
        else if (f->in_radiotap_ns) out += radiotap_ns_line(*f, fcshdr);
        else if (f->vendor == &vns) {
            out += fmt("\t00:00:00-00|%d: %.2x/%.2x/%.2x/%.2x\n", static_cast<int>(f->bit), f->data[0],
                       f->data[1], f->data[2], f->data[3]);
        }
    }
    if (w.status() != RadiotapStatus::Ok) out += "malformed radiotap data\n";
    return out;
}

TEST(RadiotapVectors, EveryVectorMatchesTheParseToolOutput) {
    SEAMPOS_REQUIRE_SHARED(dir, "data/captures/radiotap-vectors");
    int checked = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
        if (e.path().extension() != ".bin") continue;
        auto stem = e.path();
        stem.replace_extension();
        const bool fcshdr = std::filesystem::exists(stem.string() + ".args") &&
                            slurp_text(stem.string() + ".args").find("--fcshdr") != std::string::npos;
        EXPECT_EQ(parse_tool_output(slurp(e.path()), fcshdr), slurp_text(stem.string() + ".out"))
            << e.path();
        ++checked;
    }
    EXPECT_EQ(checked, 10);
}

TEST(RadiotapVectors, DecodedFieldsOfTheVectors) {
    SEAMPOS_REQUIRE_SHARED(dir, "data/captures/radiotap-vectors");
    const auto two_tsft = decode_radiotap(slurp(dir / "00.bin"));
    ASSERT_TRUE(two_tsft.ok());
    EXPECT_EQ(two_tsft.header.tsft_us, 9833440827789222417ULL);  // the first namespace's TSFT
    EXPECT_EQ(two_tsft.header.extra_radiotap_namespaces, 1U);
    EXPECT_EQ(two_tsft.header.length, 32U);

    const auto unparsed = decode_radiotap(slurp(dir / "unparsed-vendor.bin"));
    ASSERT_TRUE(unparsed.ok());
    EXPECT_EQ(unparsed.header.flags, 0x10);
    EXPECT_EQ(unparsed.header.rate_500kbps, 2);  // the first namespace's rate, not the later 4
    EXPECT_EQ(unparsed.header.channel_freq_mhz, 2462);
    EXPECT_EQ(unparsed.header.dbm_antsignal, -29);
    EXPECT_EQ(unparsed.header.antenna, 5);
    EXPECT_EQ(unparsed.header.vendor_namespaces, 1U);

    const auto malformed = decode_radiotap(slurp(dir / "malformed-vendor.bin"));
    EXPECT_EQ(malformed.status, RadiotapStatus::FieldPastLength);
    EXPECT_EQ(malformed.header.rate_500kbps, 2);  // read before the bad vendor namespace
}

// A header builder: fields appended at their natural alignment.
struct Builder {
    Bytes b{0, 0, 0, 0};
    void word(std::uint32_t w) {
        for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(w >> (8 * i)));
    }
    void field(std::uint64_t v, std::size_t size, std::size_t align) {
        while (b.size() % align != 0) b.push_back(0xEE);
        for (std::size_t i = 0; i < size; ++i) b.push_back(i < 8 ? static_cast<std::uint8_t>(v >> (8 * i)) : 0);
    }
    Bytes done() const {
        const std::size_t n = b.size();
        // Reserved before the first byte: GCC 12 at -O3 reports a false
        // -Warray-bounds on a vector grown from a braced list, then inserted into.
        Bytes out;
        out.reserve(n);
        for (const std::uint8_t x : {std::uint8_t{0}, std::uint8_t{0}, static_cast<std::uint8_t>(n),
                                     static_cast<std::uint8_t>(n >> 8)}) {
            out.push_back(x);
        }
        out.insert(out.end(), b.begin() + 4, b.end());
        return out;
    }
};

TEST(Radiotap, AllFixedFieldsAtTheirAlignment) {
    Builder h;
    h.word((1U << kRtFlags) | (1U << kRtChannel) | (1U << kRtDbmAntSignal) | (1U << kRtLockQuality) |
           (1U << kRtDbmTxPower) | (1U << kRtRxFlags) | (1U << kRtMcs) | (1U << kRtAmpdu) | (1U << kRtVht) |
           (1U << kRtTimestamp));
    h.field(0x10, 1, 1);
    h.field(0x00A0'096C, 4, 2);  // 2412 MHz, flags 0xA0 (padding byte before it)
    h.field(0xC4, 1, 1);         // -60 dBm
    h.field(77, 2, 2);
    h.field(0xFB, 1, 1);         // -5 dBm
    h.field(0x0010, 2, 2);
    h.field(0x07'21'3F, 3, 1);   // known 0x3F, flags 0x21, index 7
    h.field(0x0008'1234'5678ULL, 8, 4);
    h.field(0x0102, 2, 2);
    h.field(0, 10, 1);
    h.field(1'234'567, 8, 8);    // timestamp
    h.field(40, 2, 1);           // accuracy
    h.field(0x12, 1, 1);         // ns (spec code 2), sampling position 1
    h.field(kRtTsFlagAccuracy, 1, 1);
    const auto r = decode_radiotap(h.done());
    ASSERT_TRUE(r.ok()) << to_string(r.status);
    const auto& x = r.header;
    EXPECT_EQ(x.channel_freq_mhz, 2412);
    EXPECT_EQ(x.channel_flags, 0x00A0);
    EXPECT_EQ(x.dbm_antsignal, -60);
    EXPECT_EQ(x.lock_quality, 77);
    EXPECT_EQ(x.dbm_tx_power, -5);
    EXPECT_EQ(x.rx_flags, 0x0010);
    ASSERT_TRUE(x.mcs);
    EXPECT_EQ(x.mcs->index, 7);
    EXPECT_EQ(x.mcs->flags, 0x21);
    ASSERT_TRUE(x.ampdu);
    EXPECT_EQ(x.ampdu->reference, 0x12345678U);
    EXPECT_EQ(x.ampdu->flags, 0x0008);
    ASSERT_TRUE(x.vht);
    EXPECT_EQ(x.vht->known, 0x0102);
    ASSERT_TRUE(x.timestamp);
    EXPECT_EQ(x.timestamp->value_ns, 1'234'567);
    EXPECT_EQ(x.timestamp->accuracy, 40);
    EXPECT_EQ(x.timestamp->sampling_position, 1);
    EXPECT_FALSE(x.timestamp_unit_linux_ns);
    EXPECT_TRUE(x.fcs_at_end());
    EXPECT_FALSE(x.bad_fcs());
}

Bytes timestamp_header(std::uint8_t unit_pos, std::uint8_t flags, std::uint64_t value) {
    Builder h;
    h.word(1U << kRtTimestamp);
    h.field(value, 8, 8);
    h.field(9, 2, 1);
    h.field(unit_pos, 1, 1);
    h.field(flags, 1, 1);
    return h.done();
}

TEST(Radiotap, TimestampUnitsSpecAndLinux) {
    const auto ms = decode_radiotap(timestamp_header(0x00, 0, 5)).header;
    ASSERT_TRUE(ms.timestamp);
    EXPECT_EQ(ms.timestamp->value_ns, 5'000'000);
    EXPECT_FALSE(ms.timestamp->accuracy);  // the accuracy-known flag is clear
    const auto us = decode_radiotap(timestamp_header(0x11, kRtTsFlag32Bit | kRtTsFlagAccuracy, 936891865)).header;
    ASSERT_TRUE(us.timestamp);
    EXPECT_EQ(us.timestamp->value_ns, 936'891'865'000);
    EXPECT_TRUE(us.timestamp->counter_32bit);
    EXPECT_EQ(us.timestamp->accuracy, 9);
    const auto linux_ns = decode_radiotap(timestamp_header(0x03, 0, 42)).header;
    ASSERT_TRUE(linux_ns.timestamp);
    EXPECT_EQ(linux_ns.timestamp->value_ns, 42);
    EXPECT_EQ(linux_ns.timestamp->unit, 3);
    EXPECT_TRUE(linux_ns.timestamp_unit_linux_ns);
    const auto unknown = decode_radiotap(timestamp_header(0x07, 0, 42));
    EXPECT_TRUE(unknown.ok());
    EXPECT_EQ(unknown.header.timestamp_raw, 42U);
    EXPECT_FALSE(unknown.header.timestamp);  // no ns value can be given for unit 7
    const auto too_big = decode_radiotap(timestamp_header(0x00, 0, ~0ULL)).header;
    EXPECT_FALSE(too_big.timestamp);
}

TEST(Radiotap, UnknownBitStopsButKeepsWhatWasRead) {
    Builder h;
    h.word((1U << kRtFlags) | (1U << 28) | (1U << kRtExt));
    h.word(1U << kRtTsft);  // in radiotap bits 32+: unknown as well
    h.field(0x02, 1, 1);
    h.field(0xFFFF, 2, 1);
    const auto r = decode_radiotap(h.done());
    EXPECT_TRUE(r.ok());
    EXPECT_EQ(r.header.flags, 0x02);
    EXPECT_EQ(r.header.stopped_at_unknown_bit, 28U);
}

TEST(Radiotap, ExtendedBitsWithoutNamespaceAreUnknown) {
    Builder h;
    h.word((1U << kRtRate) | (1U << kRtExt));
    h.word(1U << 0);  // bit 32 of the radiotap namespace
    h.field(12, 1, 1);
    h.field(0, 4, 1);
    const auto r = decode_radiotap(h.done());
    EXPECT_TRUE(r.ok());
    EXPECT_EQ(r.header.rate_500kbps, 12);
    EXPECT_EQ(r.header.stopped_at_unknown_bit, 32U);
}

TEST(Radiotap, RefusedHeaders) {
    EXPECT_EQ(decode_radiotap(Bytes{0, 0, 8, 0}).status, RadiotapStatus::TooShort);
    EXPECT_EQ(decode_radiotap(Bytes{1, 0, 8, 0, 0, 0, 0, 0}).status, RadiotapStatus::BadVersion);
    EXPECT_EQ(decode_radiotap(Bytes{0, 0, 7, 0, 0, 0, 0, 0}).status, RadiotapStatus::BadLength);
    EXPECT_EQ(decode_radiotap(Bytes{0, 0, 9, 0, 0, 0, 0, 0}).status, RadiotapStatus::TooShort);
    EXPECT_EQ(decode_radiotap(Bytes{0, 0, 8, 0, 0, 0, 0, 0x80}).status, RadiotapStatus::PresentPastLength);
    // TSFT claimed but it_len leaves no room for it.
    EXPECT_EQ(decode_radiotap(Bytes{0, 0, 12, 0, 1, 0, 0, 0, 1, 2, 3, 4}).status,
              RadiotapStatus::FieldPastLength);
    const auto empty = decode_radiotap(Bytes{0, 0, 8, 0, 0, 0, 0, 0, 0x80});
    EXPECT_TRUE(empty.ok());
    EXPECT_EQ(empty.header.length, 8U);
}

TEST(Radiotap, VendorNamespaceSkippedBySkipLength) {
    Builder h;
    h.word((1U << kRtFlags) | (1U << kRtVendorNamespace) | (1U << kRtExt));
    h.word(0x7 | (1U << kRtRadiotapNamespace) | (1U << kRtExt));  // three vendor bits
    h.word(1U << kRtRate);
    h.field(0x00, 1, 1);
    h.field(0x00'5E'A0'5A, 4, 2);  // OUI 5A:5E:A0, sub-namespace 0
    h.field(5, 2, 1);              // skip_length 5
    h.field(0xAABBCCDDEEULL, 5, 1);
    h.field(22, 1, 1);             // rate, after the vendor data
    const auto r = decode_radiotap(h.done());
    ASSERT_TRUE(r.ok()) << to_string(r.status);
    EXPECT_EQ(r.header.rate_500kbps, 22);
    EXPECT_EQ(r.header.vendor_namespaces, 1U);
}

}  // namespace
