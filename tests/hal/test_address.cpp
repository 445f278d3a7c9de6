// hal/address.hpp: the one text form of MAC addresses and BD_ADDRs.
#include <gtest/gtest.h>

#include <map>
#include <type_traits>
#include <unordered_set>

#include "hal/address.hpp"

namespace seampos::hal {
namespace {

// MacAddress and BdAddr share a layout but must not convert into each other.
static_assert(!std::is_same_v<MacAddress, BdAddr>);
static_assert(!std::is_convertible_v<MacAddress, BdAddr>);
static_assert(!std::is_convertible_v<BdAddr, MacAddress>);
static_assert(MacAddress::parse("02:5e:a0:00:01:01")->octets[1] == 0x5e);  // usable at compile time

TEST(MacAddress, FormatsLowerCaseColonSeparated) {
    const MacAddress mac{0xAB, 0x01, 0xcd, 0x00, 0xff, 0x10};
    EXPECT_EQ(to_string(mac), "ab:01:cd:00:ff:10");
    EXPECT_EQ(to_string(MacAddress{}), "00:00:00:00:00:00");
    EXPECT_EQ(to_string(MacAddress{0xff, 0xff, 0xff, 0xff, 0xff, 0xff}), "ff:ff:ff:ff:ff:ff");
}

TEST(MacAddress, ParsesEitherCaseAndRoundTrips) {
    const MacAddress mac{0xAB, 0x01, 0xcd, 0x00, 0xff, 0x10};
    EXPECT_EQ(MacAddress::parse("ab:01:cd:00:ff:10"), mac);
    EXPECT_EQ(MacAddress::parse("AB:01:CD:00:FF:10"), mac);
    EXPECT_EQ(MacAddress::parse("aB:01:Cd:00:fF:10"), mac);
    for (unsigned v = 0; v < 256; ++v) {  // every octet value, in every position
        const auto o = static_cast<std::uint8_t>(v);
        const MacAddress m{o, static_cast<std::uint8_t>(255 - v), o, 0x5e, o, static_cast<std::uint8_t>(v ^ 0xa5)};
        EXPECT_EQ(MacAddress::parse(to_string(m)), m) << to_string(m);
    }
}

TEST(MacAddress, AcceptsDashesThroughoutButNoMix) {
    const MacAddress mac{0xAB, 0x01, 0xcd, 0x00, 0xff, 0x10};
    EXPECT_EQ(MacAddress::parse("ab-01-cd-00-ff-10"), mac);
    EXPECT_FALSE(MacAddress::parse("ab:01-cd:00:ff:10"));
    EXPECT_FALSE(MacAddress::parse("ab-01-cd-00-ff:10"));
}

TEST(MacAddress, RejectsMalformedText) {
    for (const char* bad : {"", "ab:01:cd:00:ff", "ab:01:cd:00:ff:10:", "ab:01:cd:00:ff:1g", "zz:01:cd:00:ff:10",
                            " ab:01:cd:00:ff:1", "ab:01:cd:00:ff:10 ", "ab.01.cd.00.ff.10", "ab01cd00ff10",
                            "a:b01:cd:00:ff:10", "+b:01:cd:00:ff:10", "ab:01:cd:00:ff:-1", "0xab:01:cd:00:ff"}) {
        EXPECT_FALSE(MacAddress::parse(bad)) << '"' << bad << '"';
        EXPECT_FALSE(BdAddr::parse(bad)) << '"' << bad << '"';
    }
}

TEST(MacAddress, OrdersAsTheTextOrders) {
    const auto a = *MacAddress::parse("02:5e:a0:00:01:ff");
    const auto b = *MacAddress::parse("02:5e:a0:00:02:00");
    const auto c = *MacAddress::parse("0a:00:00:00:00:00");
    EXPECT_LT(a, b);
    EXPECT_LT(b, c);
    EXPECT_FALSE(b < a);
    EXPECT_NE(a, b);
    std::map<MacAddress, int> by_bssid{{c, 3}, {a, 1}, {b, 2}};
    std::string printed;
    for (const auto& [mac, i] : by_bssid) printed += to_string(mac) + " ";
    EXPECT_EQ(printed, "02:5e:a0:00:01:ff 02:5e:a0:00:02:00 0a:00:00:00:00:00 ");
}

TEST(MacAddress, HashesEqualAddressesAlikeAndSeparatesNeighbours) {
    const std::hash<MacAddress> h;
    EXPECT_EQ(h(*MacAddress::parse("02:5E:A0:00:01:01")), h(*MacAddress::parse("02:5e:a0:00:01:01")));
    std::unordered_set<MacAddress> seen;
    for (unsigned v = 0; v < 256; ++v) seen.insert(MacAddress{0x02, 0x5e, 0xa0, 0, 0, static_cast<std::uint8_t>(v)});
    seen.insert(MacAddress{0x02, 0x5e, 0xa0, 0, 0, 0x07});  // already there
    EXPECT_EQ(seen.size(), 256u);
    EXPECT_TRUE(seen.count(MacAddress{0x02, 0x5e, 0xa0, 0, 0, 0x80}));
    EXPECT_FALSE(seen.count(MacAddress{0x02, 0x5e, 0xa0, 0, 1, 0x80}));
}

TEST(BdAddr, SameTextFormInPrintedOrder) {
    const auto a = BdAddr::parse("00:5E:A0:00:00:0A");
    ASSERT_TRUE(a);
    EXPECT_EQ(a->octets[0], 0x00);  // most significant octet first, as printed
    EXPECT_EQ((*a)[5], 0x0a);
    EXPECT_EQ(to_string(*a), "00:5e:a0:00:00:0a");
    EXPECT_EQ(BdAddr::parse(to_string(*a)), a);
    EXPECT_EQ(std::hash<BdAddr>{}(*a), std::hash<BdAddr>{}(*BdAddr::parse("00:5e:a0:00:00:0a")));
}

}  // namespace
}  // namespace seampos::hal
