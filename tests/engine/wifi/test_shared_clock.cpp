// engine/shared_clock: what one AP's data say about a shared reference clock's
// offset (the prior it was given divided out), and how the other APs'
// messages combine into an AP's prior.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "engine/wifi/shared_clock.hpp"
#include "engine/wifi/sync.hpp"
#include "tests/engine/wifi/square_walk.hpp"

namespace {

using namespace seampos;
using engine::ApOffsetPrior;
using engine::SharedClockMessage;

constexpr std::int64_t kUtc0Ns = 1'428'912'000'000'000'000;
constexpr double kC = engine::kSpeedOfLightMps;

// An AP at (-20, 20) whose clock reads UTC − 40 ns, heard noise-free at eight
// fixes round the square (40 s apart, five beacons each), solved with `prior`.
engine::ApSolution solve_with(const ApOffsetPrior& prior) {
    const Eigen::Vector3d ap(-20.0, 20.0, 3.0);
    engine::ApLocator locator;
    locator.set_offset_prior(prior);
    for (int i = 0; i < 8; ++i) {
        const double t_s = 40.0 * i;
        const Eigen::Vector3d rx = test::on_square(t_s);
        const std::int64_t epoch = kUtc0Ns + std::llround(t_s * 1e9);
        for (int k = 0; k < 5; ++k) {
            const std::int64_t t_ns = epoch + 100'000'000LL * k;
            const std::int64_t t_rx = t_ns + std::llround((rx - ap).norm() / kC * 1e9);
            locator.add_deferred(test::beacon_observation("sp1", t_ns - 40, t_rx, 3.0, rx, 1.0, epoch));
        }
    }
    return locator.solve_pending();
}

// The data's information does not depend on the prior they were solved with:
// two quite different priors give one message, near the clock's true offset.
TEST(SharedClock, AMessageIsWhatTheDataAloneSayWhateverThePrior) {
    const engine::ApSolution wide = solve_with({0.0, 58.7, 0.0});
    const engine::ApSolution narrow = solve_with({25.0, 15.0, 0.0});
    ASSERT_TRUE(wide.valid && narrow.valid);
    ASSERT_TRUE(wide.set_once_offset_prior.has_value());
    const auto a = engine::shared_clock_message(wide);
    const auto b = engine::shared_clock_message(narrow);
    ASSERT_TRUE(a && b);
    EXPECT_NEAR(a->var_ns2, b->var_ns2, 0.03 * a->var_ns2);
    EXPECT_NEAR(a->utc_minus_ap_ns, b->utc_minus_ap_ns, 0.1 * std::sqrt(a->var_ns2));
    EXPECT_NEAR(a->utc_minus_ap_ns, 40.0, 0.5 * std::sqrt(a->var_ns2));
    // The posterior is narrower than both the message and the prior it took.
    const double post_var = wide.cov_state(2, 2) / (engine::kMPerNs * engine::kMPerNs);
    EXPECT_LT(post_var, a->var_ns2);
    EXPECT_LT(post_var, 58.7 * 58.7);
    EXPECT_LT(std::abs(hal::seconds_of(hal::to_ns(a->t_utc) - kUtc0Ns)), 1.0);  // at the window's start
}

// A held clock's window, or one without a set-once prior, has no message.
TEST(SharedClock, OnlyAWindowThatTookASetOncePriorSpeaks) {
    const engine::ApSolution held = solve_with({0.0, 6.0, 10.0});
    ASSERT_TRUE(held.valid);
    EXPECT_FALSE(held.set_once_offset_prior.has_value());
    EXPECT_FALSE(engine::shared_clock_message(held).has_value());
    engine::ApSolution none = solve_with({0.0, 58.7, 0.0});
    none.set_once_offset_prior.reset();
    EXPECT_FALSE(engine::shared_clock_message(none).has_value());
}

// Messages are intersected with equal weights (two identical messages are one),
// carried to the receiving window's start by their rate with its variance and
// the clocks' wander, and gated against the base prior (counted).
TEST(SharedClock, APriorCombinesTheOthersMessagesByIntersection) {
    const ApOffsetPrior base{0.0, 58.7, 0.0};
    engine::SharedClockModel model;
    model.reference_sigma_ns = 1.0;
    const hal::UtcTime t0 = hal::utc_from_ns(kUtc0Ns);
    const SharedClockMessage m{t0, 30.0, 100.0, 0.0, 0.0};
    const auto one = engine::shared_clock_prior(base, t0, {m}, model);
    const auto two = engine::shared_clock_prior(base, t0, {m, m}, model);
    const double info = 1.0 / (58.7 * 58.7) + 1.0 / (100.0 + 2.0);
    EXPECT_NEAR(one.prior.sigma_ns, std::sqrt(1.0 / info), 1e-9);
    EXPECT_NEAR(one.prior.utc_minus_ap_ns, 30.0 / 102.0 / info, 1e-9);
    EXPECT_NEAR(two.prior.sigma_ns, one.prior.sigma_ns, 1e-12);
    EXPECT_EQ(two.messages_used, 2u);

    const SharedClockMessage far{t0, 2000.0, 100.0, 0.0, 0.0};
    const auto gated = engine::shared_clock_prior(base, t0, {m, far}, model);
    EXPECT_EQ(gated.messages_rejected, 1u);
    EXPECT_EQ(gated.messages_used, 1u);
    EXPECT_NEAR(gated.prior.utc_minus_ap_ns, one.prior.utc_minus_ap_ns, 1e-9);

    // 100 s earlier with a rate of 0.1 ns/s (σ 0.01 ns/s): 10 ns on, wider.
    const SharedClockMessage early{t0 - hal::Duration{100'000'000'000LL}, 20.0, 100.0, 0.1, 1e-4};
    const auto moved = engine::shared_clock_prior(base, t0, {early}, model);
    const double var = 100.0 + 1e-4 * 1e4 + model.clock.h0 / 2.0 * 100.0 * 1e18 + 2.0;
    const double moved_info = 1.0 / (58.7 * 58.7) + 1.0 / var;
    EXPECT_NEAR(moved.prior.sigma_ns, std::sqrt(1.0 / moved_info), 1e-9);
    EXPECT_NEAR(moved.prior.utc_minus_ap_ns, 30.0 / var / moved_info, 1e-9);

    const auto alone = engine::shared_clock_prior(base, t0, {}, model);
    EXPECT_EQ(alone.prior.utc_minus_ap_ns, base.utc_minus_ap_ns);
    EXPECT_EQ(alone.prior.sigma_ns, base.sigma_ns);
}

}  // namespace
