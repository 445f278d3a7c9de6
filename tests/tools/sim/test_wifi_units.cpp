// Pure parts of the WiFi simulator: frame bytes, AP clock noise, [wifi] parsing.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include <toml++/toml.h>
#include <zlib.h>

#include "tools/sim/ap_clock.hpp"
#include "tools/sim/scenario_parse.hpp"
#include "tools/sim/wifi_frame.hpp"

namespace seampos::sim {
namespace {

std::uint64_t le(const std::vector<std::uint8_t>& b, std::size_t at, int n) {
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(b.at(at + static_cast<std::size_t>(i))) << (8 * i);
    return v;
}

BeaconFields sample_beacon() {
    BeaconFields b;
    b.bssid = parse_mac("02:5E:A0:00:01:03");
    b.ssid = "seampos-ap3";
    b.channel = 11;
    b.sequence = 0x0ABC;
    b.tsf_us = 0x0102030405060708ULL;
    b.beacon_interval_tu = 100;
    b.tx_time_ns = -1234567890123LL;  // any int64, sign included
    return b;
}

TEST(WifiFrame, RadiotapLayoutHasEveryFieldAtItsAlignedOffset) {
    RadiotapFields r;
    r.tsft_us = 0x1122334455667788ULL;
    r.rate_500kbps = 2;
    r.channel_freq_mhz = 2462;
    r.channel_flags = 0x00A0;
    r.dbm_antsignal = -77;
    r.timestamp = 0xA1A2A3A4A5A6A7A8ULL;
    r.timestamp_accuracy = 6;
    const auto b = encode_radiotap(r);
    ASSERT_EQ(b.size(), kRadiotapLength);
    EXPECT_EQ(le(b, 2, 2), kRadiotapLength);
    EXPECT_EQ(le(b, 4, 4), 0x0040002FU);
    EXPECT_EQ(le(b, 8, 8), r.tsft_us);
    EXPECT_EQ(b[16], 0x10);
    EXPECT_EQ(b[17], 2);
    EXPECT_EQ(le(b, 18, 2), 2462U);
    EXPECT_EQ(le(b, 20, 2), 0x00A0U);
    EXPECT_EQ(static_cast<std::int8_t>(b[22]), -77);
    EXPECT_EQ(le(b, 24, 8), r.timestamp);
    EXPECT_EQ(le(b, 32, 2), 6U);
    EXPECT_EQ(b[34], kTimestampUnitNs);
    EXPECT_EQ(b[35], kTimestampFlagAccuracy);
}

TEST(WifiFrame, BeaconMpduFieldsVendorIeAndFcs) {
    const BeaconFields f = sample_beacon();
    const auto m = encode_beacon(f);
    ASSERT_GE(m.size(), 40U);
    EXPECT_EQ(m[0], 0x80);
    EXPECT_EQ(m[1], 0x00);
    for (int i = 4; i < 10; ++i) EXPECT_EQ(m[static_cast<std::size_t>(i)], 0xFF);
    for (std::size_t i = 0; i < 6; ++i) {
        EXPECT_EQ(m[10 + i], f.bssid[i]);
        EXPECT_EQ(m[16 + i], f.bssid[i]);
    }
    EXPECT_EQ(le(m, 22, 2), 0x0ABCU << 4);
    EXPECT_EQ(le(m, 24, 8), f.tsf_us);
    EXPECT_EQ(le(m, 32, 2), 100U);
    EXPECT_EQ(le(m, 34, 2), 1U);
    EXPECT_EQ(m[36], 0);  // SSID element
    EXPECT_EQ(m[37], f.ssid.size());
    EXPECT_EQ(std::string(m.begin() + 38, m.begin() + 38 + static_cast<long>(f.ssid.size())), f.ssid);
    const uLong crc = crc32(crc32(0L, Z_NULL, 0), m.data(), static_cast<uInt>(m.size() - 4));
    EXPECT_EQ(le(m, m.size() - 4, 4), crc);
    EXPECT_EQ(find_tx_time_ie(m, true), f.tx_time_ns);
    const auto no_fcs = encode_beacon(f, false);
    EXPECT_EQ(no_fcs.size() + 4, m.size());
    EXPECT_EQ(find_tx_time_ie(no_fcs, false), f.tx_time_ns);
}

TEST(WifiFrame, VendorIeAbsentOrForeignIsNotRead) {
    BeaconFields f = sample_beacon();
    f.tx_time_ns.reset();
    const auto m = encode_beacon(f);
    EXPECT_FALSE(find_tx_time_ie(m, true).has_value());
    auto changed = encode_beacon(sample_beacon(), false);
    // The IE is last: change its version byte to one this code does not know.
    changed[changed.size() - 9] = kTxTimeIeVersion + 1;
    EXPECT_FALSE(find_tx_time_ie(changed, false).has_value());
    changed.resize(changed.size() - 3);  // truncated element
    EXPECT_FALSE(find_tx_time_ie(changed, false).has_value());
}

TEST(WifiFrame, MacParsingAndChannelPlan) {
    EXPECT_EQ(parse_mac("0a:Bc:00:ff:10:9F"), (MacAddress{0x0A, 0xBC, 0x00, 0xFF, 0x10, 0x9F}));
    EXPECT_THROW(parse_mac("0a:bc:00:ff:10"), std::invalid_argument);
    EXPECT_THROW(parse_mac("0a-bc:00:ff:10:9f"), std::invalid_argument);
    EXPECT_THROW(parse_mac("0g:bc:00:ff:10:9f"), std::invalid_argument);
    EXPECT_EQ(standard_channel_freq_mhz(1), 2412);
    EXPECT_EQ(standard_channel_freq_mhz(6), 2437);
    EXPECT_EQ(standard_channel_freq_mhz(14), 2484);
    EXPECT_EQ(standard_channel_freq_mhz(36), 5180);
    EXPECT_EQ(standard_channel_freq_mhz(20), 0);
    EXPECT_EQ(beacon_rate_500kbps(2437), 2);
    EXPECT_EQ(beacon_rate_500kbps(5180), 12);
}

// Allan deviation of each noise type against its Table 3-1 formula. Asymptotic
// formulas: checked at m >= 4 (at m = 1 flicker/random-walk FM differ by ~20% by
// construction). 2^15 samples x 4 seeds; the mean ratio's spread measured over 8
// seeds was under 5%, so 10% is a real check with margin (docs/sim-wifi.md).
TEST(ApClockNoise, AllanDeviationMatchesTheHValues) {
    const double tau0 = 0.1024;
    const std::size_t n = std::size_t{1} << 15;
    const ClockNoiseH hv;
    const std::pair<ClockNoiseType, double> types[] = {
        {ClockNoiseType::WhitePhase, hv.h2},      {ClockNoiseType::FlickerPhase, hv.h1},
        {ClockNoiseType::WhiteFrequency, hv.h0},  {ClockNoiseType::FlickerFrequency, hv.hm1},
        {ClockNoiseType::RandomWalkFrequency, hv.hm2}};
    for (const auto& [type, h] : types) {
        std::vector<std::vector<double>> runs;
        for (int r = 0; r < 4; ++r) {
            Rng rng = make_rng(42, "adev-test", static_cast<std::uint64_t>(r) * 8 + static_cast<std::uint64_t>(type));
            runs.push_back(power_law_phase(type, h, tau0, n, rng));
        }
        for (const std::size_t m : {4, 16, 64}) {
            double ratio = 0.0;
            for (const auto& x : runs) ratio += overlapping_adev(x, tau0, m);
            ratio /= static_cast<double>(runs.size());
            ratio /= std::sqrt(expected_avar(type, h, static_cast<double>(m) * tau0, 1.0 / (2.0 * tau0)));
            EXPECT_NEAR(ratio, 1.0, 0.10) << "type " << static_cast<int>(type) << " m " << m;
        }
    }
}

TEST(ApClockNoise, ScaledSumFollowsTheSummedFormulaAndSlopesDiffer) {
    ClockNoiseH hv;
    hv.scale = 1e-6;
    const double tau0 = 0.1024;
    Rng rng = make_rng(3, "adev-sum");
    const auto x = power_law_phase(hv, tau0, std::size_t{1} << 15, rng);
    for (const std::size_t m : {4, 32}) {
        const double expected = std::sqrt(expected_avar(hv, static_cast<double>(m) * tau0, 1.0 / (2.0 * tau0)));
        EXPECT_NEAR(overlapping_adev(x, tau0, m) / expected, 1.0, 0.15) << m;
    }
    // White phase alone falls as 1/tau; random-walk FM rises as sqrt(tau).
    Rng a = make_rng(3, "slope", 0);
    Rng b = make_rng(3, "slope", 1);
    const auto wp = power_law_phase(ClockNoiseType::WhitePhase, 1e-12, tau0, 8192, a);
    const auto rw = power_law_phase(ClockNoiseType::RandomWalkFrequency, 1e-12, tau0, 8192, b);
    EXPECT_LT(overlapping_adev(wp, tau0, 64), 0.1 * overlapping_adev(wp, tau0, 4));
    EXPECT_GT(overlapping_adev(rw, tau0, 64), 2.0 * overlapping_adev(rw, tau0, 4));
}

TEST(ApClock, ReadsOffsetPlusRateAndInvertsToTheNanosecond) {
    ClockNoiseH quiet;
    quiet.scale = 0.0;
    Rng rng = make_rng(1, "apclock", 0);
    const ApClock c(12.0, 5'000'000'000, quiet, 0.1024, 60'000'000'000, rng);
    EXPECT_EQ(c.read_ns(0), 5'000'000'000);
    EXPECT_EQ(c.read_ns(10'000'000'000), 5'000'000'000 + 10'000'000'000 + 120'000);  // 12 ppm of 10 s
    ClockNoiseH noisy;
    Rng rng2 = make_rng(1, "apclock", 1);
    const ApClock d(-3.0, 777, noisy, 0.1024, 60'000'000'000, rng2);
    for (const std::int64_t t : {0LL, 1'234'567'891LL, 33'000'000'017LL, 59'999'999'999LL}) {
        EXPECT_NEAR(static_cast<double>(d.true_from_clock_ns(d.read_ns(t)) - t), 0.0, 1.0) << t;
    }
    // The drift is a real process: not zero, and the same for the same stream.
    EXPECT_NE(d.drift_ns(30'000'000'000), 0.0);
    Rng rng3 = make_rng(1, "apclock", 1);
    const ApClock e(-3.0, 777, noisy, 0.1024, 60'000'000'000, rng3);
    EXPECT_EQ(e.read_ns(33'000'000'017), d.read_ns(33'000'000'017));
}

// A synced clock reads UTC, each setting N(0, σ) off, and between settings
// only its drift since that setting: no rate error however large the spec's ppm.
TEST(ApClock, SyncedClockReadsUtcPlusTheSettingErrorAndTheDriftSinceIt) {
    constexpr std::int64_t kUtc0 = 1'428'912'000'000'000'000;  // 2015-04-13T08:00:00Z
    constexpr std::int64_t kSecond = 1'000'000'000;
    ClockNoiseH quiet;
    quiet.scale = 0.0;
    Rng rng = make_rng(1, "apclock", 0);
    const ApClock exact = ApClock::synced(kUtc0, 0.0, 0.0, quiet, 0.1024, 60 * kSecond, rng);
    EXPECT_EQ(exact.offset_ppm(), 0.0);
    for (const std::int64_t t : {std::int64_t{0}, 7 * kSecond, 59 * kSecond}) EXPECT_EQ(exact.read_ns(t), kUtc0 + t);
    // Settings every 10 s, 50 ns off each: constant within a setting, new after it.
    Rng rng2 = make_rng(1, "apclock", 1);
    const ApClock stepped = ApClock::synced(kUtc0, 10.0, 50.0, quiet, 0.1024, 60 * kSecond, rng2);
    const auto error_ns = [&](std::int64_t t) { return static_cast<double>(stepped.read_ns(t) - kUtc0 - t); };
    std::vector<double> settings;
    for (int k = 0; k < 5; ++k) {
        const std::int64_t start = k * 10 * kSecond + kSecond;  // clear of the one-step ramp
        EXPECT_NEAR(error_ns(start), error_ns(start + 8 * kSecond), 1.0) << k;
        settings.push_back(error_ns(start));
    }
    double spread = 0.0;
    for (double e : settings) spread = std::max(spread, std::abs(e - settings.front()));
    EXPECT_GT(spread, 5.0);  // drawn afresh, not one offset for the run
    // With noise: each setting starts the drift again from the setting error.
    ClockNoiseH noisy;
    noisy.scale = 1e-7;
    noisy.h0 = 1.06e-10;
    Rng rng3 = make_rng(1, "apclock", 2);
    const ApClock held = ApClock::synced(kUtc0, 10.0, 0.0, noisy, 0.1024, 60 * kSecond, rng3);
    for (int k = 0; k < 5; ++k) {
        const std::int64_t grid = std::llround(k * 98 * 0.1024e9);  // 98 = round(10 s / 102.4 ms) steps
        EXPECT_NEAR(held.drift_ns(grid), 0.0, 1e-6) << k;  // set exactly at each setting's grid point
    }
    EXPECT_NE(held.drift_ns(5 * kSecond), 0.0);
    for (const std::int64_t t : {1'234'567'891LL, 33'000'000'017LL}) {
        EXPECT_NEAR(static_cast<double>(held.true_from_clock_ns(held.read_ns(t)) - t), 0.0, 1.0) << t;
    }
}

// Net-time (§4.5.3): every AP set to one reference WAP's clock. Each setting
// takes the reference's error from UTC at that instant, so all APs share it, and
// it moves only as the reference drifts: not a fresh draw at each setting.
TEST(ApClock, ClocksSetToOneReferenceShareItsErrorAtEverySetting) {
    constexpr std::int64_t kUtc0 = 1'428'912'000'000'000'000;
    constexpr std::int64_t kSecond = 1'000'000'000;
    constexpr double kStep = 0.1024;
    ClockNoiseH quiet;
    quiet.scale = 0.0;
    ClockNoiseH noisy;  // the Table 4-1 scenarios' DWC levels
    noisy.scale = 1e-7;
    noisy.h0 = 1.06e-10;
    noisy.hm1 = 1e-13;
    noisy.hm2 = 7e-17;
    Rng ref_rng = make_rng(3, "apreference", 0);
    const ReferenceClock reference(58.7, noisy, kStep, 200 * kSecond, ref_rng);
    const double offset_ns = reference.error_ns(0);
    EXPECT_GT(std::abs(offset_ns), 1.0);  // a draw of N(0, 58.7 ns), static
    std::vector<ApClock> aps;
    for (int a = 0; a < 3; ++a) {
        Rng rng = make_rng(3, "apclock", static_cast<std::uint64_t>(a));
        aps.push_back(ApClock::synced(kUtc0, 10.0, 58.7, quiet, kStep, 200 * kSecond, rng, &reference));
    }
    double moved_ns = 0.0;
    for (int k = 0; k < 19; ++k) {
        const std::int64_t grid = std::llround(k * 98 * kStep * 1e9);  // each setting's grid point
        const std::int64_t t = grid + kSecond;                        // clear of the one-step ramp
        const double want = reference.error_ns(grid);
        for (const ApClock& ap : aps) EXPECT_NEAR(static_cast<double>(ap.read_ns(t) - kUtc0 - t), want, 1.0) << k;
        moved_ns = std::max(moved_ns, std::abs(want - offset_ns));
    }
    // The reference drifts (ns over minutes), far less than a fresh 58.7 ns draw would move.
    EXPECT_GT(moved_ns, 0.1);
    EXPECT_LT(moved_ns, 40.0);
}

TEST(WifiSpecParse, DefaultsKeysAndErrorsNamingTheKey) {
    EXPECT_FALSE(parse_wifi_spec(nullptr, "s.toml").enabled);
    const auto t = toml::parse(R"(
        sensitivity_dbm = -85
        time_reference = "network"
        network_time_sigma_ns = 40.0
        hm1 = 5e-20
        clock_noise_scale = 0.5
        channel_access = false
        ap_clock = "synced"
        ap_resync_s = 10
        ap_sync_sigma_ns = 6
        ap_sync_source = "reference-ap"
        [channel_freq_mhz]
        6 = 2437.0
    )");
    const WifiSpec s = parse_wifi_spec(&t, "s.toml");
    EXPECT_TRUE(s.enabled);
    EXPECT_EQ(s.sensitivity_dbm, -85.0);
    EXPECT_EQ(s.time_reference, "network");
    EXPECT_EQ(s.network_time_sigma_ns, 40.0);
    EXPECT_EQ(s.clock_noise.hm1, 5e-20);
    EXPECT_EQ(s.clock_noise.h0, ClockNoiseH{}.h0);
    EXPECT_EQ(s.clock_noise.scale, 0.5);
    EXPECT_FALSE(s.channel_access);
    EXPECT_EQ(s.ap_clock, "synced");
    EXPECT_EQ(s.ap_resync_s, 10.0);
    EXPECT_EQ(s.ap_sync_sigma_ns, 6.0);
    EXPECT_EQ(s.ap_sync_source, "reference-ap");
    EXPECT_EQ(parse_wifi_spec(nullptr, "s.toml").ap_sync_source, "utc");
    EXPECT_EQ(s.channel_freq_mhz.at(6), 2437.0);
    const auto expect_error = [](const char* text, const std::string& key) {
        const auto bad = toml::parse(text);
        try {
            parse_wifi_spec(&bad, "s.toml");
            ADD_FAILURE() << "accepted: " << text;
        } catch (const ScenarioError& e) {
            EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
        }
    };
    expect_error("sensitivty_dbm = -80", "sensitivty_dbm");
    expect_error("time_reference = \"ntp\"", "time_reference");
    expect_error("ap_sync_source = \"ntp\"", "ap_sync_source");
    expect_error("h0 = -1.0", "h0");
    expect_error("ap_clock = \"gps\"", "ap_clock");
    expect_error("ap_sync_sigma_ns = -1", "ap_sync_sigma_ns");
    expect_error("[channel_freq_mhz]\nsix = 2437.0", "channel_freq_mhz.six");
}

}  // namespace
}  // namespace seampos::sim
