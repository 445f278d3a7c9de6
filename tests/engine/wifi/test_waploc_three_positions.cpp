// Why Table 4-1's single-phone tests 1 and 3 (three reference positions kept
// from the start) locate no AP where the AP clocks run free (their offset and
// rate unknown: scenarios/table4-1-single-gnss.toml), in the locator's own
// Cramér-Rao bound on the scenario's walk: keep-first's three cannot, the best
// three could, but choosing those needs the AP's position (docs/wifi-chain.md
// "Three positions"). Clocks set to UTC, as the thesis's are, change that.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <optional>
#include <vector>

#include "engine/wifi/waploc.hpp"
#include "engine/wifi/chain.hpp"

namespace seampos {
namespace {

constexpr std::int64_t kEpoch0Ns = 1'428'912'000'000'000'000;
constexpr double kWalkPeriodS = 320.0;     // scenarios/table4-1-single-gnss.toml: 80 m square at 1 m/s
constexpr double kFixSigmaPerAxisM = 1.38;  // its fixes' bound in seampos eval: 1.95 m horizontal
constexpr double kTimingSigmaNs = 1.0;      // receive and transmit time each (optimistic: lowers the bound)
constexpr int kBeaconsPerFix = 10;          // 100 TU beacons, one fix per second

// The scenario's walk: the perimeter from (-40, -40) eastwards, anticlockwise.
Eigen::Vector3d walk_enu_m(double t_s) {
    const double s = std::fmod(t_s, kWalkPeriodS);
    if (s < 80.0) return {-40.0 + s, -40.0, 0.0};
    if (s < 160.0) return {40.0, -40.0 + (s - 80.0), 0.0};
    if (s < 240.0) return {40.0 - (s - 160.0), 40.0, 0.0};
    return {-40.0, 40.0 - (s - 240.0), 0.0};
}

// The bound for references at the fixes of these epochs (s into the walk),
// with the engine's drift prior σ (its walking radial-speed allowance).
// An offset prior: the AP clock set to UTC (engine/waploc ApOffsetPrior).
double bound_m(const std::vector<double>& epochs_s, const Eigen::Vector3d& ap_m, double drift_sigma_mps,
               const std::optional<engine::ApOffsetPrior>& utc = std::nullopt) {
    engine::ApLocatorConfig config;
    config.policy = engine::ReferencePolicy::KeepFirst;
    config.max_references = epochs_s.size();
    config.min_cross_spread_m = 0.0;  // the bound of any set, collinear ones included
    engine::ApLocator locator(config);
    locator.set_drift_prior(0.0, drift_sigma_mps);
    if (utc) locator.set_offset_prior(*utc);
    for (double epoch_s : epochs_s) {
        const std::int64_t fix_ns = kEpoch0Ns + std::llround(epoch_s * 1e9);
        for (int k = 0; k < kBeaconsPerFix; ++k) {
            const double t_s = epoch_s + k * 0.1024;
            engine::ApObservation o;
            o.device = "sp1";
            const std::int64_t t_ns = kEpoch0Ns + std::llround(t_s * 1e9);
            o.t_rx_utc = hal::utc_from_ns(t_ns);
            o.t_rx_sigma_ns = kTimingSigmaNs;
            o.tx_sigma_ns = kTimingSigmaNs;
            o.t_tx_ap = hal::ap_tsf_from_ns(t_ns);
            o.rx_enu_m = walk_enu_m(epoch_s);
            o.rx_cov_enu_m2 = Eigen::Vector3d(kFixSigmaPerAxisM * kFixSigmaPerAxisM,
                                              kFixSigmaPerAxisM * kFixSigmaPerAxisM, 9.0)
                                  .asDiagonal();
            o.reference_utc = hal::utc_from_ns(fix_ns);
            o.rx_offset_m = walk_enu_m(t_s) - o.rx_enu_m;
            locator.add_deferred(o);
        }
    }
    return locator.position_bound_m(ap_m).value_or(std::numeric_limits<double>::infinity());
}

struct BestTriple {
    double bound_m = std::numeric_limits<double>::infinity();
    std::vector<double> epochs_s;
};

// The lowest bound over every three fixes 10 s apart on one lap.
BestTriple best_three(const Eigen::Vector3d& ap_m, double drift_sigma_mps) {
    BestTriple best;
    constexpr double kStepS = 10.0;
    const int n = static_cast<int>(kWalkPeriodS / kStepS);
    for (int a = 0; a < n; ++a) {
        for (int b = a + 1; b < n; ++b) {
            for (int c = b + 1; c < n; ++c) {
                const std::vector<double> epochs{a * kStepS, b * kStepS, c * kStepS};
                const double bound = bound_m(epochs, ap_m, drift_sigma_mps);
                if (bound < best.bound_m) best = {bound, epochs};
            }
        }
    }
    return best;
}

const std::vector<Eigen::Vector3d> kAps{{-20, -20, 3}, {20, -20, 3}, {20, 20, 3}, {-20, 20, 3}};

// The fixes keep-first keeps on this walk (engine::waploc_thesis_test(1)).
const std::vector<double> kKeepFirstEpochsS{0, 30, 171};

// A clock held to UTC by settings every resync_s, each off by setting_sigma_ns:
// its σ between settings adds the scenarios' white-FM wander (h0 × scale
// 1.06e-17) over one interval, as seampos eval configures it.
engine::ApOffsetPrior held_clock(double setting_sigma_ns, double resync_s) {
    const double wander_ns = std::sqrt(1.06e-17 / 2.0 * resync_s) * 1e9;
    return {0.0, std::hypot(setting_sigma_ns, wander_ns), resync_s};
}

// Keep-first's three (engine::waploc_thesis_test: the first fix, the next one
// 30 m on, the first that spreads the three 10 m RMS across their line: on the
// far side, at 171 s) cannot locate any AP within the located σ on a free clock.
TEST(WaplocThreePositions, KeepFirstsThreeFixesOfTheWalkBoundNoApWithinTheLocatedSigma) {
    const double located_sigma_m = engine::WifiChainConfig{}.max_located_sigma_m;
    const std::vector<double>& first_three = kKeepFirstEpochsS;
    std::vector<Eigen::Vector3d> at;
    for (double t : first_three) at.push_back(walk_enu_m(t));
    const auto preset = engine::waploc_thesis_test(1).locator;
    ASSERT_GE(engine::reference_line(at).cross_spread_m, preset.min_cross_spread_m);
    ASSERT_LT(engine::reference_line({at[0], at[1], walk_enu_m(170)}).cross_spread_m, preset.min_cross_spread_m);
    ASSERT_GE((at[1] - at[0]).norm(), preset.min_reference_spacing_m);
    for (const auto& ap : kAps) {
        const double bound = bound_m(first_three, ap, engine::kWalkingRadialSpeedMps);
        std::printf("AP (%+.0f, %+.0f): fixes at 0, 30, 171 s: bound %.2f m\n", ap.x(), ap.y(), bound);
        EXPECT_GT(bound, located_sigma_m);
    }
}

// The thesis's WAP clocks are set to UTC (§4.5.3; scenarios
// table4-1-single-*-synced): set once to GNSS time's 6 ns, the rate known to
// the engine's default 1 ppb (0.3 m/s), the same three bound every AP within
// the located σ; so do clocks set every 10 s (held: 9.4 ns, τ 10 s, the
// eval's configuration of table4-1-single-gnss-resynced). Network time's
// 58.7 ns settings (17.6 m) do not when set every 10 s (each reference its own
// error: 23-52 m), and bound only two of the four within it when set once.
TEST(WaplocThreePositions, OnClocksSetToGnssTimeKeepFirstsThreeBoundEveryApWithinTheLocatedSigma) {
    const double located_sigma_m = engine::WifiChainConfig{}.max_located_sigma_m;
    const std::vector<double>& first_three = kKeepFirstEpochsS;
    const double rate_mps = engine::SyncedApClocks{}.rate_sigma_ppb * 1e-9 * engine::kSpeedOfLightMps;
    for (const auto& ap : kAps) {
        const double once = bound_m(first_three, ap, rate_mps, engine::ApOffsetPrior{0.0, 6.0, 0.0});
        const double held = bound_m(first_three, ap, rate_mps, held_clock(6.0, 10.0));
        const double network_once = bound_m(first_three, ap, rate_mps, engine::ApOffsetPrior{0.0, 58.7, 0.0});
        const double network = bound_m(first_three, ap, rate_mps, held_clock(58.7, 10.0));
        std::printf("AP (%+.0f, %+.0f): fixes at 0, 30, 171 s: bound %.2f m set once, %.2f m held; to network "
                    "time %.2f m, %.2f m\n",
                    ap.x(), ap.y(), once, held, network_once, network);
        EXPECT_LT(once, located_sigma_m);
        EXPECT_LT(held, located_sigma_m);
        EXPECT_GT(network, located_sigma_m);
    }
}

// The information is there on the walk: the best three fixes, chosen knowing
// where the AP is, bound it within the located σ (at about the thesis's 12.3 m
// mean for test 1), as do seven fixes 40 s apart (test 2's number) or three
// with the drift known to 0.01 m/s.
TEST(WaplocThreePositions, TheBestThreeSevenOrAKnownDriftBoundEveryApWithinIt) {
    const double located_sigma_m = engine::WifiChainConfig{}.max_located_sigma_m;
    const std::vector<double> seven{0, 40, 80, 120, 160, 200, 240};
    for (const auto& ap : kAps) {
        const BestTriple best = best_three(ap, engine::kWalkingRadialSpeedMps);
        const double with_seven = bound_m(seven, ap, engine::kWalkingRadialSpeedMps);
        const BestTriple known_drift = best_three(ap, 0.01);
        std::printf("AP (%+.0f, %+.0f): best three fixes (%.0f, %.0f, %.0f s) %.2f m; seven 40 s apart %.2f m; "
                    "best three with the drift known to 0.01 m/s %.2f m\n",
                    ap.x(), ap.y(), best.epochs_s[0], best.epochs_s[1], best.epochs_s[2], best.bound_m, with_seven,
                    known_drift.bound_m);
        EXPECT_LT(best.bound_m, located_sigma_m);
        EXPECT_LT(with_seven, located_sigma_m);
        EXPECT_LT(known_drift.bound_m, best.bound_m);
    }
}

}  // namespace
}  // namespace seampos
