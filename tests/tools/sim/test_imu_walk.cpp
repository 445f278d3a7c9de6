// The walking model: steps, gravity and turns in the sensor frame, sensor errors, clock.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "tests/tools/sim/test_imu_walk.hpp"
#include "tools/sim/imu_walk.hpp"

using namespace seampos::sim;
using namespace seampos::sim::test;

namespace {

ImuTrace walk(std::uint64_t seed = 7, ImuSpec spec = {}) {
    spec.enabled = true;
    return simulate_walk(synthetic_truth(), spec, seed, 0);
}

double seconds(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }

}  // namespace

TEST(ImuWalk, StepCountMatchesDistanceOverStepLength) {
    const ImuTrace tr = walk();
    EXPECT_NEAR(tr.distance_m, synthetic_distance_m(), 0.05);
    const double walked = std::accumulate(tr.steps.begin(), tr.steps.end(), 0.0,
                                          [](double a, const StepEvent& e) { return a + e.length_m; });
    // Completed steps cover the distance up to less than one (the unfinished) step.
    EXPECT_LE(walked, tr.distance_m + 1e-9);
    EXPECT_LT(tr.distance_m - walked, 0.7);
    const double expected = synthetic_distance_m() / ImuSpec{}.step_length_m;
    EXPECT_NEAR(static_cast<double>(tr.steps.size()), expected, 0.03 * expected);
    for (std::size_t i = 0; i < tr.steps.size(); ++i) EXPECT_EQ(tr.steps[i].index, i + 1);
}

TEST(ImuWalk, StepsOnlyWhileWalkingAtTheCadenceOfTheSpeed) {
    const ImuTrace tr = walk();
    std::size_t first_leg = 0;
    for (const auto& e : tr.steps) {
        const double t = seconds(e.t_true_ns);
        EXPECT_FALSE(t > 21.02 && t < 26.0) << "a step while standing at " << t;
        if (t < 21.02) ++first_leg;
    }
    // 24 m at 0.5 m per step; cadence = 1.2 / 0.5 = 2.4 steps/s.
    EXPECT_NEAR(static_cast<double>(first_leg), 48.0, 2.0);
    ASSERT_GT(tr.steps.size(), 2U);
    EXPECT_NEAR(tr.steps[1].position_m.x() - tr.steps[0].position_m.x(), tr.steps[1].length_m, 0.01);
}

TEST(ImuWalk, VerticalBouncePeaksOncePerStep) {
    const ImuTrace tr = walk();
    // Count upward crossings of g + half the peak in the true vertical force on the first leg.
    int peaks = 0;
    bool above = false;
    for (const auto& s : tr.samples) {
        if (seconds(s.t_true_ns) > 21.0) break;
        const bool now = s.true_accel_mps2[2] > kStandardGravity_mps2 + 0.5 * ImuSpec{}.vertical_peak_mps2;
        if (now && !above) ++peaks;
        above = now;
    }
    std::size_t steps = 0;
    for (const auto& e : tr.steps) steps += seconds(e.t_true_ns) < 21.0 ? 1 : 0;
    EXPECT_NEAR(peaks, static_cast<double>(steps), 1.0);
}

TEST(ImuWalk, AtRestReadsGravityPlusBiasWithTheDatasheetNoise) {
    const ImuSpec spec;
    const ImuTrace tr = walk();
    double sum = 0.0, sum2 = 0.0, gsum = 0.0;
    int n = 0;
    for (const auto& s : tr.samples) {
        const double t = seconds(s.t_true_ns);
        if (t < 21.5 || t > 25.5) continue;
        sum += s.accel_mps2[2];
        sum2 += s.accel_mps2[2] * s.accel_mps2[2];
        gsum += s.gyro_radps[0];
        ++n;
    }
    ASSERT_GT(n, 300);
    const double mean = sum / n;
    const double sd = std::sqrt(sum2 / n - mean * mean);
    EXPECT_NEAR(mean, kStandardGravity_mps2 + tr.accel_bias_mps2[2], 0.01);
    EXPECT_NEAR(sd, accel_noise_sigma_mps2(spec), 0.15 * accel_noise_sigma_mps2(spec));
    // Gyro x at rest: the constant bias plus a random walk of a few mdeg/s over 25 s.
    EXPECT_NEAR(gsum / n, tr.gyro_bias_radps[0], 5e-4);
    EXPECT_NE(tr.accel_bias_mps2[2], 0.0);
}

TEST(ImuWalk, GyroZIntegratesToTheTurn) {
    ImuSpec spec;
    const ImuTrace tr = walk(7, spec);
    double heading = 0.0;
    double measured = 0.0;
    const double dt = 1.0 / spec.rate_hz;
    for (const auto& s : tr.samples) {
        heading += s.true_gyro_radps[2] * dt;
        if (seconds(s.t_true_ns) > 25.0 && seconds(s.t_true_ns) < 28.0) measured += s.gyro_radps[2] * dt;
    }
    EXPECT_NEAR(heading, std::numbers::pi / 2.0, 0.02);
    // Over 3 s the measured rate adds bias x 3 s (plus noise and walk, well under 0.01 rad).
    EXPECT_NEAR(measured, std::numbers::pi / 2.0 + 3.0 * tr.gyro_bias_radps[2], 0.02);
    // The turn while walking pulls the phone to the left (-x): centripetal v x omega.
    double lateral = 0.0;
    int n = 0;
    for (const auto& s : tr.samples) {
        if (seconds(s.t_true_ns) > 26.1 && seconds(s.t_true_ns) < 26.9) {
            lateral += s.true_accel_mps2[0];
            ++n;
        }
    }
    EXPECT_LT(lateral / n, -0.5 * kSpeed * kTurnRate);
}

TEST(ImuWalk, TimestampsFollowTheDeviceClockAndIncrease) {
    const ImuSpec spec;
    const ImuTrace tr = walk();
    ASSERT_GT(tr.samples.size(), 4000U);
    const auto period = static_cast<std::int64_t>(1e9 / spec.rate_hz);
    EXPECT_LT(tr.samples.front().t_true_ns, period);
    for (std::size_t i = 1; i < tr.samples.size(); ++i) {
        const auto& s = tr.samples[i];
        ASSERT_GT(s.t_stamp_ns, tr.samples[i - 1].t_stamp_ns);
        const std::int64_t clock = synthetic_truth().mono_ns(s.t_true_ns);
        ASSERT_GE(s.t_stamp_ns, clock);
        ASSERT_LT(s.t_stamp_ns - clock, 200'000);  // 10 sigma of the 20 us latency spread
    }
}

TEST(ImuWalk, SameSeedSameTraceOtherSeedOther) {
    const ImuTrace a = walk(11);
    const ImuTrace b = walk(11);
    const ImuTrace c = walk(12);
    ASSERT_EQ(a.samples.size(), b.samples.size());
    for (std::size_t i = 0; i < a.samples.size(); ++i) {
        ASSERT_EQ(a.samples[i].t_stamp_ns, b.samples[i].t_stamp_ns);
        ASSERT_EQ(a.samples[i].accel_mps2, b.samples[i].accel_mps2);
        ASSERT_EQ(a.samples[i].gyro_radps, b.samples[i].gyro_radps);
    }
    ASSERT_EQ(a.steps.size(), b.steps.size());
    EXPECT_NE(a.samples[100].accel_mps2, c.samples[100].accel_mps2);
}
