// The AP map entry: validation and the APMAP socket class (bssid text: tests/hal/test_address.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tests/daemon/apmap/support.hpp"
#include "daemon/apmap/ap_map.hpp"

namespace seampos::daemon {
namespace {

TEST(ApMapValidate, RefusesNonFiniteAndOutOfRange) {
    auto e = test::make_entry(1, 1);
    EXPECT_FALSE(validate_entry(e));
    auto nan_cov = e;
    nan_cov.position->cov_enu_m2[2][1] = std::numeric_limits<double>::quiet_NaN();
    EXPECT_TRUE(validate_entry(nan_cov));
    auto inf_drift = test::make_entry(1, 2);  // (1+2)%3 == 0: no clock, so add one
    inf_drift.clock = ApClock{};
    inf_drift.clock->drift_ppb = std::numeric_limits<double>::infinity();
    EXPECT_TRUE(validate_entry(inf_drift));
    auto lat = e;
    lat.position->lat_deg = 90.5;
    EXPECT_TRUE(validate_entry(lat));
    auto hdop = e;
    hdop.hdop = -1.0;
    EXPECT_TRUE(validate_entry(hdop));
    auto dev = e;
    dev.devices.push_back("");
    EXPECT_TRUE(validate_entry(dev));
}

TEST(ApMapJson, ClassFirstApsInBssidOrderAllFields) {
    std::vector<ApMapEntry> entries{test::make_entry(7, 10), test::make_entry(2, 11)};
    const auto j = encode_apmap(entries);
    EXPECT_EQ(j.begin().key(), "class");
    EXPECT_EQ(j["class"], "APMAP");
    ASSERT_EQ(j["aps"].size(), 2u);
    EXPECT_EQ(j["aps"][0]["bssid"], "02:5e:00:00:00:02");
    EXPECT_EQ(j["aps"][1]["bssid"], "02:5e:00:00:00:07");
    const auto& ap = j["aps"][1];
    const auto& e = entries[0];
    EXPECT_EQ(ap["ssid"], e.ssid);
    EXPECT_FALSE(ap.contains("ssid_hex"));
    EXPECT_EQ(ap["revision"], 10u);
    EXPECT_EQ(ap["updated_utc_ns"], e.updated_utc_ns);
    EXPECT_EQ(ap["updated"], "2023-11-14T22:13:20.000000010Z");
    EXPECT_EQ(ap["position"]["east_m"], e.position->east_m);
    EXPECT_EQ(ap["position"]["altHAE"], e.position->h_m);
    EXPECT_EQ(ap["position"]["cov_enu_m2"][1][2], e.position->cov_enu_m2[1][2]);
    ASSERT_TRUE(e.clock);
    EXPECT_EQ(ap["clock"]["offset_ns"], e.clock->offset_ns);
    EXPECT_EQ(ap["clock"]["drift_ppb"], e.clock->drift_ppb);
    EXPECT_EQ(ap["clock"]["cov_ns_ppb"][0][1], e.clock->cov_ns_ppb[0][1]);
    EXPECT_EQ(ap["clock"]["includes_propagation"], e.clock->includes_propagation);
    EXPECT_EQ(ap["hdop"], e.hdop);
    EXPECT_EQ(ap["references"], e.reference_count);
    EXPECT_EQ(ap["outliers"], e.outlier_count);
    EXPECT_EQ(ap["devices"], nlohmann::ordered_json(e.devices));
    // Same map, same bytes, whatever order the entries come in.
    std::vector<ApMapEntry> reversed{entries[1], entries[0]};
    EXPECT_EQ(encode_apmap(reversed).dump(), j.dump());
}

TEST(ApMapJson, AbsentPartsAreOmittedAndBadUtf8IsSafe) {
    auto e = test::make_entry(3, 3);  // (3+3)%3 == 0: no clock
    ASSERT_FALSE(e.clock);
    e.position.reset();
    e.ssid = std::string("caf\xc3", 4);  // truncated UTF-8 sequence
    const auto j = encode_apmap({e});
    const auto& ap = j["aps"][0];
    EXPECT_FALSE(ap.contains("position"));
    EXPECT_FALSE(ap.contains("clock"));
    EXPECT_EQ(ap["ssid_hex"], "636166c3");
    // A strict dump would throw on invalid UTF-8; the encoder replaced it.
    EXPECT_NO_THROW((void)j.dump());
    EXPECT_EQ(ap["ssid"].get<std::string>().substr(0, 3), "caf");
}

TEST(ApMapJson, EmptyMapIsAnEmptyList) {
    EXPECT_EQ(encode_apmap({}).dump(), R"({"class":"APMAP","aps":[]})");
}

}  // namespace
}  // namespace seampos::daemon
