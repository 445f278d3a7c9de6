// Every driver of the registry lists its counters itself, each under a unique
// snake_case name with a one-line meaning (hal/source.hpp): STATUS shows them
// by name without the daemon naming them. A new driver fails here until its
// minimal options are added to kSpecs and its counters are explained.
#include <gtest/gtest.h>

#include <map>
#include <set>
#include <string>

#include "drivers/registry.hpp"
#include "drivers/replay/replay_source.hpp"

namespace seampos {
namespace {

struct Discard final : hal::MeasurementSink {
    void on_measurement(const hal::Measurement&) override {}
};

// The options each driver needs to be built; nothing is opened before a wake.
const std::map<std::string, std::map<std::string, std::string>> kSpecs = {
    {"nmea-tty", {{"path", "/nonexistent/ttyX"}}},
    {"gpsd", {{"host", "127.0.0.1"}, {"port", "1"}}},
    {"pps-kernel", {{"path", "/nonexistent/pps9"}}},
    {"pps-gpio", {{"chip", "gpiochip99"}, {"line", "1"}}},
    {"wifi-monitor", {{"interface", "mon-none"}}},
    {"wifi-ftm", {{"interface", "wlan-none"}, {"targets", "02:00:00:00:00:01@2412"}}},
};

void expect_explained(const hal::Counters& counters, const std::string& what) {
    ASSERT_FALSE(counters.empty()) << what;
    std::set<std::string> names;
    for (const auto& c : counters) {
        EXPECT_TRUE(names.emplace(c.name).second) << what << ": " << c.name << " twice";
        EXPECT_EQ(c.name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_"), std::string_view::npos)
            << what << ": " << c.name;
        EXPECT_FALSE(c.meaning.empty()) << what << ": " << c.name << " has no meaning";
        EXPECT_EQ(c.meaning.find('\n'), std::string_view::npos) << what << ": " << c.name;
    }
}

TEST(DriverCounters, EveryRegistryDriverExplainsEveryCounter) {
    Discard sink;
    for (const auto& entry : drivers::driver_table()) {
        const auto spec = kSpecs.find(std::string(entry.name));
        ASSERT_NE(spec, kSpecs.end()) << entry.name << ": add its minimal options to kSpecs";
        const auto source = drivers::make_source({std::string(entry.name), "dev0", spec->second}, sink, nullptr);
        expect_explained(source->counters(), std::string(entry.name));
    }
}

TEST(DriverCounters, TheReplayDriverExplainsEveryCounter) {
    Discard sink;
    drivers::replay::ReplayOptions options;
    options.fast = true;
    const drivers::replay::ReplaySource source(std::filesystem::path(SEAMPOS_BINARY_DIR) / "demo-recording",
                                               options, sink);
    expect_explained(source.counters(), "replay");
}

}  // namespace
}  // namespace seampos
