// The bridge engine ↔ AP map (daemon/ap_map_sync): record → entry mapping,
// merging live records over stored entries, stored entries as engine priors,
// and the commit path's bookkeeping with a real store.
#include <gtest/gtest.h>

#include <cmath>

#include "daemon/apmap/ap_map_sync.hpp"
#include "support.hpp"

using namespace seampos;
using daemon::ApMapEntry;

namespace {

const engine::Geodetic kOrigin{51.999, -0.987, 146.0};

engine::ApRecord located_record(std::uint8_t last, double east_m, double north_m) {
    engine::ApRecord r;
    r.bssid = {0x02, 0x5e, 0xa0, 0x01, 0x00, last};
    r.ssid = "wap" + std::to_string(last);
    r.location.valid = true;
    r.location.ap_enu_m = {east_m, north_m, 3.0};
    r.location.cov_enu_m2 << 4.0, 0.5, 0.0, 0.7, 9.0, 0.0, 0.0, 0.0, 9.0;  // slightly asymmetric on purpose
    r.location.hdop = 1.25;
    r.location.reference_count = 7;
    r.location.outlier_count = 2;
    engine::ApClockState c;
    c.t_utc = hal::utc_from_ns(1'428'912'000'000'000'000);
    c.offset_ns = 123'456'789;
    c.offset_frac_ns = 1.75;  // outside ApClock's [-1, 1): must be folded into offset_ns
    c.rate_ppb = 3000.5;
    c.cov_ns_ppb << 25.0, -0.5, -0.5, 0.01;
    c.includes_propagation = false;
    r.clock = c;
    r.last_heard_utc = hal::utc_from_ns(1'428'912'010'000'000'000);
    r.devices = {"sp2", "sp1"};
    r.revision = 5;
    return r;
}

}  // namespace

TEST(ApMapSync, RecordBecomesAnEntryWithWgs84AndFoldedClockFraction) {
    const engine::LocalFrame frame(kOrigin);
    const engine::ApRecord r = located_record(1, -20.0, 15.0);
    const ApMapEntry e = daemon::entry_from_record(r, frame);
    ASSERT_TRUE(e.position.has_value());
    EXPECT_DOUBLE_EQ(e.position->east_m, -20.0);
    EXPECT_DOUBLE_EQ(e.position->north_m, 15.0);
    const engine::Geodetic g = frame.to_geodetic({-20.0, 15.0, 3.0});
    EXPECT_DOUBLE_EQ(e.position->lat_deg, g.lat_deg);
    EXPECT_DOUBLE_EQ(e.position->lon_deg, g.lon_deg);
    EXPECT_DOUBLE_EQ(e.position->h_m, g.h_m);
    // Back through the frame: the WGS84 point is the ENU point.
    const Eigen::Vector3d back = frame.to_enu({e.position->lat_deg, e.position->lon_deg, e.position->h_m});
    EXPECT_NEAR(back.x(), -20.0, 1e-6);
    EXPECT_NEAR(back.y(), 15.0, 1e-6);
    EXPECT_DOUBLE_EQ(e.position->cov_enu_m2[0][1], 0.6);  // symmetrised
    EXPECT_DOUBLE_EQ(e.position->cov_enu_m2[1][0], 0.6);
    EXPECT_DOUBLE_EQ(e.hdop, 1.25);
    EXPECT_EQ(e.reference_count, 7u);
    EXPECT_EQ(e.outlier_count, 2u);
    ASSERT_TRUE(e.clock.has_value());
    EXPECT_EQ(e.clock->offset_ns, 123'456'790);
    EXPECT_DOUBLE_EQ(e.clock->offset_frac_ns, 0.75);
    EXPECT_DOUBLE_EQ(e.clock->drift_ppb, 3000.5);
    EXPECT_EQ(e.clock->ref_utc_ns, 1'428'912'000'000'000'000);
    EXPECT_FALSE(e.clock->includes_propagation);
    EXPECT_EQ(e.updated_utc_ns, 1'428'912'010'000'000'000);
    EXPECT_EQ(e.devices, (std::vector<std::string>{"sp1", "sp2"}));
    EXPECT_EQ(e.revision, 0u);
    EXPECT_FALSE(daemon::validate_entry(e).has_value());
}

TEST(ApMapSync, UnlocatedRecordOrNoFrameHasNoPosition) {
    engine::ApRecord r = located_record(2, 1.0, 2.0);
    EXPECT_FALSE(daemon::entry_from_record(r, std::nullopt).position.has_value());
    r.location.valid = false;
    const ApMapEntry e = daemon::entry_from_record(r, engine::LocalFrame(kOrigin));
    EXPECT_FALSE(e.position.has_value());
    EXPECT_EQ(e.hdop, 0.0);
    EXPECT_TRUE(e.clock.has_value());
}

TEST(ApMapSync, StoredEntryBecomesTheEnginePrior) {
    const ApMapEntry e = test::make_entry(3, 9);
    const auto s = daemon::stored_ap_from_entry(e);
    ASSERT_TRUE(s.has_value());
    EXPECT_EQ(s->bssid, e.bssid);
    EXPECT_EQ(s->ssid, e.ssid);
    EXPECT_DOUBLE_EQ(s->lat_deg, e.position->lat_deg);
    EXPECT_DOUBLE_EQ(s->lon_deg, e.position->lon_deg);
    EXPECT_DOUBLE_EQ(s->h_m, e.position->h_m);
    EXPECT_DOUBLE_EQ(s->cov_enu_m2(1, 1), e.position->cov_enu_m2[1][1]);
    EXPECT_DOUBLE_EQ(s->cov_enu_m2(0, 2), e.position->cov_enu_m2[0][2]);
    EXPECT_DOUBLE_EQ(s->hdop, e.hdop);
    EXPECT_EQ(s->reference_count, e.reference_count);
    ApMapEntry no_pos = e;
    no_pos.position.reset();
    EXPECT_FALSE(daemon::stored_ap_from_entry(no_pos).has_value());
}

TEST(ApMapSync, LiveOverStoredKeepsWhatTheLiveRecordLacks) {
    ApMapEntry stored = test::make_entry(4, 20);
    stored.revision = 20;
    stored.devices = {"old"};
    ApMapEntry live;
    live.bssid = stored.bssid;
    live.clock = daemon::ApClock{};
    live.clock->offset_ns = 42;
    live.devices = {"new"};
    live.updated_utc_ns = stored.updated_utc_ns + 1;
    ApMapEntry m = daemon::merge_entry(stored, live);
    EXPECT_EQ(m.position, stored.position);  // not re-solved: the stored position stays
    EXPECT_EQ(m.hdop, stored.hdop);
    EXPECT_EQ(m.clock->offset_ns, 42);
    EXPECT_EQ(m.devices, (std::vector<std::string>{"new", "old"}));
    EXPECT_EQ(m.updated_utc_ns, stored.updated_utc_ns + 1);
    EXPECT_EQ(m.revision, 20u);
    EXPECT_EQ(m.ssid, stored.ssid);  // an empty live SSID does not erase it

    live.position = daemon::ApPosition{};
    live.position->east_m = 99.0;
    live.hdop = 3.5;
    m = daemon::merge_entry(stored, live);
    EXPECT_EQ(m.position->east_m, 99.0);
    EXPECT_EQ(m.hdop, 3.5);

    // Lists: union by bssid, sorted.
    const ApMapEntry a = test::make_entry(1, 1);
    const ApMapEntry c = test::make_entry(7, 1);
    const auto merged = daemon::merge_entries({c, stored}, {a, live});
    ASSERT_EQ(merged.size(), 3u);
    EXPECT_EQ(merged[0].bssid, a.bssid);
    EXPECT_EQ(merged[1].bssid, stored.bssid);
    EXPECT_EQ(merged[1].position->east_m, 99.0);
    EXPECT_EQ(merged[2].bssid, c.bssid);
}

TEST(ApMapSync, OffWhenEmptyOrDefaultFolderMissing) {
    daemon::ApMapSync off("", false);
    EXPECT_EQ(off.state(), "off");
    EXPECT_EQ(off.store(), nullptr);
    engine::Engine engine(engine::EngineConfig{});
    off.attach(engine);
    EXPECT_EQ(off.commit(engine), 0u);
    EXPECT_TRUE(off.current(engine).empty());
    // The default path under a folder that does not exist here: off, not an error.
    if (!std::filesystem::exists(std::filesystem::path(daemon::kDefaultApMapFile).parent_path())) {
        daemon::ApMapSync def(std::string(daemon::kDefaultApMapFile), false);
        EXPECT_EQ(def.state(), "off");
        EXPECT_TRUE(def.file().empty());
    }
}

TEST(ApMapSync, StoredEntriesReachTheEngineAndTheCurrentMap) {
    test::TempDir tmp;
    const auto file = tmp.path() / "sub" / "apmap.sqlite";  // a chosen path gets its folder
    {
        daemon::ApMapStore store(file);
        ASSERT_TRUE(store.is_open()) << store.last_error();
        std::vector<ApMapEntry> batch{test::make_entry(1, 1), test::make_entry(2, 1)};
        batch[1].position.reset();  // not located: not an engine prior
        ASSERT_TRUE(store.upsert(batch).has_value());
    }
    daemon::ApMapSync sync(file.string(), true);
    ASSERT_EQ(sync.state(), "open");
    engine::EngineConfig config;
    config.origin = kOrigin;
    engine::Engine engine(config);
    sync.attach(engine);
    EXPECT_EQ(sync.counters().given_to_engine, 1u);
    const auto now = sync.current(engine);
    ASSERT_EQ(now.size(), 2u);
    EXPECT_EQ(now[0], sync.store()->entries()[0]);
    EXPECT_EQ(now[1], sync.store()->entries()[1]);
    // Whatever the engine did with the loads, committing writes nothing new
    // for APs it only took from the map.
    sync.commit(engine);
    EXPECT_EQ(sync.store()->entries()[0], now[0]);
    EXPECT_EQ(sync.counters().failed_commits, 0u);
    EXPECT_FALSE(sync.has_pending(engine));
}
