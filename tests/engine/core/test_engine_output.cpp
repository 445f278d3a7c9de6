// The engine's output contract (engine/core/output.hpp): every candidate fix,
// published or not; each measurement's outcome; the peer messages in order.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <variant>
#include <vector>

#include "engine/engine.hpp"

using namespace seampos;

namespace {

constexpr std::int64_t kUtc0Ns = 1'700'000'000'000'000'000;
constexpr std::int64_t kMono0Ns = 5'000'000'000'123;

// A device clock without drift: the outcome, not the mapping, is under test.
hal::MonoTime mono_at(std::int64_t since_utc0_ns) { return hal::mono_from_ns(kMono0Ns + since_utc0_ns); }

hal::PpsEdge edge(const std::string& device, int k) {
    return {device, mono_at(k * hal::kNsPerSecond), static_cast<std::uint64_t>(k + 1)};
}

// Epoch k names UTC second k and arrives 50 ms after its edge, at enu_m.
hal::GnssFix epoch(const std::string& device, int k, const engine::LocalFrame& frame, const Eigen::Vector3d& enu_m) {
    hal::GnssFix g;
    g.device = device;
    g.t_rx = mono_at(k * hal::kNsPerSecond + 50'000'000);
    g.t_utc = hal::utc_from_ns(kUtc0Ns + k * hal::kNsPerSecond);
    g.mode = hal::FixMode::Fix3D;
    const engine::Geodetic p = frame.to_geodetic(enu_m);
    g.lat_deg = p.lat_deg;
    g.lon_deg = p.lon_deg;
    g.alt_msl_m = p.h_m;
    g.geoid_sep_m = 0.0;
    g.hdop = 1.0;
    return g;
}

// A square walk of side 40 m around the origin, 1 m per second.
Eigen::Vector3d walk(int s) {
    const int i = s % 160;
    const double a = static_cast<double>(i % 40);
    switch (i / 40) {
        case 0: return {-20.0 + a, -20.0, 1.5};
        case 1: return {20.0, -20.0 + a, 1.5};
        case 2: return {20.0 - a, 20.0, 1.5};
        default: return {-20.0, 20.0 - a, 1.5};
    }
}

hal::MacAddress ap_address(std::size_t a) { return {2, 0, 0, 0, 0, static_cast<std::uint8_t>(a + 1)}; }

bool same_fix(const engine::Fix& a, const engine::Fix& b) {
    return a.source == b.source && a.t_mono == b.t_mono && a.enu_m == b.enu_m;
}

const engine::Geodetic kOrigin{52.0, -1.0, 100.0};

}  // namespace

// FTM ranges to four APs while the device walks: with a GNSS fix ten times
// sharper than WiFi's the arbiter publishes none of WiFi's candidates, yet
// the output carries them; once GNSS stops, WiFi's candidates are published.
TEST(EngineOutput, CarriesTheCandidatesTheArbiterDidNotPublish) {
    engine::EngineConfig config;
    config.origin = kOrigin;
    engine::Engine e(config);
    const engine::LocalFrame frame(kOrigin);
    const std::vector<Eigen::Vector3d> aps{{-10, -10, 3}, {12, -9, 3}, {11, 13, 3}, {-9, 12, 3}};
    std::mt19937_64 rng(21);
    std::normal_distribution<double> z(0.0, 1.0);
    int withheld = 0, published_wifi = 0, published_gnss = 0;
    int last_gnss_s = 0;
    for (int s = 0; s < 400; ++s) {
        const bool gnss = s < 320;  // the last 80 s: no GNSS
        EXPECT_TRUE(engine::accepted(e.on_measurement(edge("d1", s)).outcome) || s == 0);
        if (gnss) {
            hal::GnssFix g = epoch("d1", s, frame, walk(s));
            g.errors = hal::GnssErrorStats{};
            g.errors->std_lat_m = g.errors->std_lon_m = 0.02;
            g.errors->std_alt_m = 0.05;
            const auto out = e.on_measurement(g);
            EXPECT_EQ(out.outcome, engine::MeasurementOutcome::Accepted);
            ASSERT_TRUE(out.published);
            ASSERT_EQ(out.candidates.size(), 1U);
            EXPECT_TRUE(same_fix(out.candidates[0], *out.published));
            ++published_gnss;
            last_gnss_s = s;
        }
        for (std::size_t a = 0; a < aps.size(); ++a) {
            hal::WifiRange r;
            r.device = "d1";
            r.t = mono_at(s * hal::kNsPerSecond + 100'000'000 + 25'000'000 * static_cast<std::int64_t>(a));
            r.bssid = ap_address(a);
            r.range_m = (walk(s) - aps[a]).norm() + 1.8 + 0.2 * z(rng);
            r.range_var_m2 = 0.04;
            const auto out = e.on_measurement(r);
            EXPECT_EQ(out.outcome, engine::MeasurementOutcome::Accepted);
            if (out.candidates.empty()) {
                EXPECT_FALSE(out.published);
                continue;
            }
            ASSERT_EQ(out.candidates.size(), 1U);
            EXPECT_EQ(out.candidates[0].source, engine::FixSource::Wifi);
            if (!out.published) {
                // Only a fresh GNSS fix competes (WifiChainConfig::gnss_fresh_s).
                EXPECT_LE(s - last_gnss_s, config.wifi.gnss_fresh_s) << s;
                ++withheld;
                continue;
            }
            EXPECT_TRUE(same_fix(out.candidates[0], *out.published));
            ++published_wifi;
        }
    }
    EXPECT_GT(withheld, 100);
    EXPECT_GE(published_wifi, 70);
    EXPECT_EQ(e.counters().wifi_fixes, static_cast<std::uint64_t>(published_wifi));
    EXPECT_EQ(e.counters().fixes, static_cast<std::uint64_t>(published_gnss + published_wifi));
}

TEST(EngineOutput, ARejectedPpsEdgeSaysWhy) {
    using engine::MeasurementOutcome;
    engine::EngineConfig config;
    config.origin = kOrigin;
    engine::Engine e(config);
    const engine::LocalFrame frame(kOrigin);
    // No NMEA time yet: kept for one to name it, not used.
    EXPECT_EQ(e.on_measurement(edge("d0", 0)).outcome, MeasurementOutcome::PpsUnlabelled);
    EXPECT_EQ(e.on_measurement(epoch("d0", 0, frame, Eigen::Vector3d::Zero())).outcome, MeasurementOutcome::Accepted);
    for (int k = 1; k < 10; ++k) {
        EXPECT_EQ(e.on_measurement(edge("d0", k)).outcome, MeasurementOutcome::Accepted) << k;
        e.on_measurement(epoch("d0", k, frame, Eigen::Vector3d::Zero()));
    }
    hal::PpsEdge doubled = edge("d0", 9);
    doubled.t_assert = mono_at(9 * hal::kNsPerSecond + 200'000'000);
    EXPECT_EQ(e.on_measurement(doubled).outcome, MeasurementOutcome::PpsDoubled);
    EXPECT_EQ(e.on_measurement(edge("d0", 8)).outcome, MeasurementOutcome::PpsOutOfOrder);
    hal::PpsEdge implausible = edge("d0", 10);
    implausible.t_assert = hal::mono_from_ns(-1);
    EXPECT_EQ(e.on_measurement(implausible).outcome, MeasurementOutcome::PpsImplausible);
    // 300 ms late: labelled second 10 by prediction, then far outside the gate.
    hal::PpsEdge late = edge("d0", 10);
    late.t_assert = mono_at(10 * hal::kNsPerSecond + 300'000'000);
    const auto out = e.on_measurement(late);
    EXPECT_EQ(out.outcome, MeasurementOutcome::PpsGated);
    EXPECT_FALSE(engine::accepted(out.outcome));
    EXPECT_STREQ(engine::to_string(out.outcome), "pps edge gated");
    EXPECT_EQ(e.clock("d0")->counters().gated, 1U);
    EXPECT_EQ(e.on_measurement(edge("d0", 11)).outcome, MeasurementOutcome::Accepted);
    EXPECT_TRUE(out.candidates.empty());
    EXPECT_TRUE(out.peer_messages.empty());
}

TEST(EngineOutput, GnssBeaconAndUnconsumedOutcomes) {
    using engine::MeasurementOutcome;
    engine::Engine e({});
    const engine::LocalFrame frame(kOrigin);
    hal::WifiBeacon b;
    b.device = "d0";
    b.t_rx = mono_at(0);
    EXPECT_EQ(e.on_measurement(b).outcome, MeasurementOutcome::BeaconNotUsed);  // no clock, no frame
    hal::WifiRange r;
    r.device = "d0";
    r.t = mono_at(0);
    r.range_m = 10.0;
    EXPECT_EQ(e.on_measurement(r).outcome, MeasurementOutcome::RangeNotUsed);
    hal::GnssFix g = epoch("d0", 0, frame, Eigen::Vector3d::Zero());
    g.mode = hal::FixMode::NoFix;
    g.t_utc.reset();
    EXPECT_EQ(e.on_measurement(g).outcome, MeasurementOutcome::GnssWithoutTimeOrPosition);
    g.t_utc = hal::utc_from_ns(kUtc0Ns);
    EXPECT_EQ(e.on_measurement(g).outcome, MeasurementOutcome::GnssWithoutPosition);
    g = epoch("d0", 1, frame, Eigen::Vector3d::Zero());
    g.t_utc.reset();
    const auto undated = e.on_measurement(g);
    EXPECT_EQ(undated.outcome, MeasurementOutcome::GnssWithoutTime);
    EXPECT_TRUE(engine::accepted(undated.outcome));
    EXPECT_TRUE(undated.published);
    EXPECT_TRUE(undated.peer_messages.empty());  // peers cannot use an undated fix
    const auto sky = e.on_measurement(hal::GnssSky{"d0", mono_at(0), std::nullopt, {}, 1.0, 1.0, 1.0});
    EXPECT_EQ(sky.outcome, MeasurementOutcome::NotConsumedYet);
    EXPECT_FALSE(engine::accepted(sky.outcome));
    EXPECT_EQ(e.on_measurement(hal::ImuSample{"d0", mono_at(0), {}, {}}).outcome, MeasurementOutcome::NotConsumedYet);
    EXPECT_STREQ(engine::to_string(MeasurementOutcome::NotConsumedYet), "no module consumes this type yet");
}

// Two beacons heard between dated fixes become pseudoranges at the next fix:
// its output holds the fix for the peers, then both observations, in the
// order heard, with sequence numbers running on across outputs.
TEST(EngineOutput, PeerMessagesComeInOrder) {
    engine::EngineConfig config;
    config.origin = kOrigin;
    config.wifi.max_locating_sigma_ns = 1e6;  // kernel receive times locate here
    engine::Engine e(config);
    const engine::LocalFrame frame(kOrigin);
    std::vector<engine::PeerMessage> sent;
    std::vector<std::size_t> per_epoch;
    for (int k = 0; k < 6; ++k) {
        e.on_measurement(edge("d0", k));
        const auto out = e.on_measurement(epoch("d0", k, frame, {5.0 * k, 0.0, 1.5}));
        per_epoch.push_back(out.peer_messages.size());
        sent.insert(sent.end(), out.peer_messages.begin(), out.peer_messages.end());
        for (std::size_t a = 0; a < 2; ++a) {
            hal::WifiBeacon b;
            b.device = "d0";
            b.bssid = ap_address(a);
            b.t_rx = mono_at(k * hal::kNsPerSecond + 400'000'000 + 100'000'000 * static_cast<std::int64_t>(a));
            b.t_tx_ap = hal::ap_tsf_from_ns(123'000'000 + k * hal::kNsPerSecond);
            EXPECT_TRUE(e.on_measurement(b).peer_messages.empty());
        }
    }
    ASSERT_EQ(per_epoch.front(), 1U);  // nothing heard before the first fix
    for (std::size_t k = 1; k < per_epoch.size(); ++k) EXPECT_EQ(per_epoch[k], 3U) << k;
    ASSERT_EQ(sent.size(), 1U + 3U * (per_epoch.size() - 1));
    for (std::size_t i = 0; i < sent.size(); ++i) {
        EXPECT_EQ(sent[i].sequence, i + 1);
        EXPECT_EQ(sent[i].sender, "d0");
        // After the first epoch's lone fix: [fix, AP 0, AP 1] per epoch.
        const std::size_t slot = i == 0 ? 0 : (i - 1) % 3;
        EXPECT_EQ(std::holds_alternative<engine::PeerGnssFix>(sent[i].body), slot == 0) << i;
        if (const auto* o = std::get_if<engine::PeerApObservation>(&sent[i].body)) {
            EXPECT_EQ(o->bssid, ap_address(slot - 1)) << i;
        }
    }
    EXPECT_EQ(e.counters().peer_sent, sent.size());
}
