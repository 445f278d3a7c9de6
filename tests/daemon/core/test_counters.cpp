// Counters that list themselves (hal/counter_list.hpp): every field of each
// module's counters struct is listed once, under a unique name with a
// meaning, documented in docs/socket-api.md, and STATUS shows the lists.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <bit>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>

#include "daemon/apmap/ap_map_sync.hpp"
#include "daemon/socket/protocol.hpp"
#include "engine/engine.hpp"

namespace {

namespace engine = seampos::engine;
namespace proto = seampos::daemon::protocol;
using seampos::hal::CounterList;

std::string socket_api_doc() {
    std::ifstream in(std::filesystem::path(SEAMPOS_SOURCE_DIR) / "docs" / "socket-api.md");
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

// Fills the struct's fields with 1, 2, 3, ... (they are all uint64_t, which
// the size check below enforces) and checks its list shows each value once:
// a field added to the struct but not to its list fails here.
template <class Counters>
void expect_complete_list(const char* what) {
    static_assert(std::is_trivially_copyable_v<Counters>);
    constexpr std::size_t kFields = sizeof(Counters) / sizeof(std::uint64_t);
    static_assert(kFields * sizeof(std::uint64_t) == sizeof(Counters), "counters are uint64_t fields");
    std::array<std::uint64_t, kFields> values{};
    for (std::size_t i = 0; i < kFields; ++i) values[i] = i + 1;
    const CounterList list = list_counters(std::bit_cast<Counters>(values));
    ASSERT_EQ(list.size(), kFields) << what;
    std::set<std::uint64_t> seen;
    std::set<std::string> names;
    const std::string doc = socket_api_doc();
    for (const auto& entry : list) {
        seen.insert(entry.value);
        EXPECT_TRUE(names.insert(std::string(entry.name)).second) << what << ": " << entry.name << " twice";
        EXPECT_FALSE(entry.meaning.empty()) << what << ": " << entry.name;
        EXPECT_EQ(entry.meaning.find('\n'), std::string_view::npos) << what << ": " << entry.name;
        // Appended piece by piece: GCC 12 at -O3 reports a false -Wrestrict on
        // `"literal" + std::string` (GCC bug 105651).
        std::string quoted("`");
        quoted.append(entry.name).append("`");
        EXPECT_NE(doc.find(quoted), std::string::npos)
            << what << ": " << entry.name << " is not in docs/socket-api.md";
    }
    EXPECT_EQ(seen.size(), kFields) << what << ": a field is listed twice or not at all";
}

}  // namespace

TEST(Counters, EveryModuleListsEveryCounterOnceWithAMeaning) {
    expect_complete_list<engine::EngineCounters>("EngineCounters");
    expect_complete_list<engine::ClockCounters>("ClockCounters");
    expect_complete_list<engine::WifiCounters>("WifiCounters");
    expect_complete_list<engine::FtmCounters>("FtmCounters");
    expect_complete_list<seampos::daemon::ApMapSyncCounters>("ApMapSyncCounters");
    expect_complete_list<seampos::daemon::ApMapStoreCounters>("ApMapStoreCounters");
}

TEST(Counters, ApMapSyncAndStoreNamesDoNotClashInTheirSharedObject) {
    std::set<std::string> names;
    for (const auto& c : list_counters(seampos::daemon::ApMapSyncCounters{})) names.emplace(c.name);
    for (const auto& c : list_counters(seampos::daemon::ApMapStoreCounters{})) {
        EXPECT_TRUE(names.emplace(c.name).second) << c.name;
    }
}

TEST(Counters, StatusShowsTheListsPeerAndFtmIncluded) {
    engine::EngineCounters e;
    e.peer_received = 5;
    e.wifi_fixes = 2;
    engine::FtmCounters f;
    f.ranges_used = 9;
    proto::StatusSnapshot s;
    proto::append_counters(s.engine, list_counters(e));
    proto::append_counters(s.ftm, list_counters(f));
    s.clocks.push_back({"gnss0", std::nullopt, engine::ClockCounters{}});
    const auto st = nlohmann::json::parse(proto::encode_status(s));
    EXPECT_EQ(st["engine"]["peer_received"], 5);
    EXPECT_EQ(st["engine"]["peer_sent"], 0);
    EXPECT_EQ(st["engine"]["wifi_fixes"], 2);
    EXPECT_EQ(st["ftm"]["ranges_used"], 9);
    EXPECT_EQ(st["ftm"].size(), list_counters(f).size());
    EXPECT_EQ(st["clocks"][0]["counters"].size(), list_counters(engine::ClockCounters{}).size());
    EXPECT_EQ(st["clocks"][0]["counters"]["unlocks"], 0);
}
