#include <gtest/gtest.h>

#include "drivers/registry.hpp"
#include "support.hpp"

namespace seampos {
namespace {

using drivers::DriverOptionError;
using drivers::DriverSpec;

std::string bad_key(const DriverSpec& spec) {
    test::CollectingSink sink;
    try {
        drivers::make_source(spec, sink, nullptr);
    } catch (const DriverOptionError& e) {
        return e.key + ": " + e.what();
    }
    return "";
}

TEST(Registry, NmeaTtyRowBuildsATtySource) {
    const auto* entry = drivers::find_driver("nmea-tty");
    ASSERT_NE(entry, nullptr);
    EXPECT_EQ(entry->option_keys.size(), 2u);
    // Every row has a unique name, a description and a factory.
    for (const auto& row : drivers::driver_table()) {
        EXPECT_EQ(drivers::find_driver(row.name), &row) << row.name;
        EXPECT_FALSE(row.description.empty()) << row.name;
        EXPECT_NE(row.make, nullptr) << row.name;
    }
    test::CollectingSink sink;
    auto src = drivers::make_source({"nmea-tty", "gps7", {{"path", "/dev/ttyS0"}, {"baud", "4800"}}}, sink, nullptr);
    ASSERT_NE(src, nullptr);
    EXPECT_EQ(src->name(), "nmea-tty:gps7");
    EXPECT_EQ(src->fd(), -1);
}

TEST(Registry, BadOptionsNameTheirKey) {
    EXPECT_EQ(bad_key({"nmea-tty", "g", {{"path", "/dev/x"}, {"bsud", "9600"}}}).rfind("bsud: ", 0), 0u);
    EXPECT_EQ(bad_key({"nmea-tty", "g", {{"path", "/dev/x"}, {"baud", "1234"}}}).rfind("baud: ", 0), 0u);
    EXPECT_EQ(bad_key({"nmea-tty", "g", {{"path", "/dev/x"}, {"baud", "96OO"}}}).rfind("baud: ", 0), 0u);
    EXPECT_EQ(bad_key({"nmea-tty", "g", {}}).rfind("path: ", 0), 0u);
    test::CollectingSink sink;
    EXPECT_THROW(drivers::make_source({"sirf-binary", "g", {}}, sink, nullptr), std::invalid_argument);
    EXPECT_EQ(drivers::find_driver("nope"), nullptr);
}

}  // namespace
}  // namespace seampos
