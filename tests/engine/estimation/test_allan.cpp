// Overlapping ADEV against the closed forms of white PM and white FM noise.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "engine/estimation/allan.hpp"

namespace {

using seampos::engine::allan::overlapping_adev;
using seampos::engine::allan::overlapping_adev_octaves;

TEST(Allan, WhitePhaseMatchesClosedForm) {
    // x_i iid N(0, σx²): E[(x_{i+2m} − 2x_{i+m} + x_i)²] = 6σx², so σ_y²(τ) = 3σx²/τ².
    std::mt19937_64 rng(7);
    std::normal_distribution<double> n(0.0, 1e-9);
    std::vector<double> x(1 << 15);
    for (auto& v : x) v = n(rng);
    const double tau0 = 0.1;
    for (int m : {1, 4, 16, 64}) {
        const auto p = overlapping_adev(x, tau0, m);
        ASSERT_TRUE(p);
        const double expected = std::sqrt(3.0) * 1e-9 / (m * tau0);
        EXPECT_NEAR(p->adev / expected, 1.0, 0.05) << "m=" << m;
        EXPECT_EQ(p->terms, x.size() - 2 * static_cast<std::size_t>(m));
    }
}

TEST(Allan, WhiteFrequencyMatchesClosedForm) {
    // y_i iid N(0, σy²) integrated to phase: σ_y²(mτ0) = σy²/m (= h0/(2τ), σy² = h0/(2τ0)).
    std::mt19937_64 rng(11);
    const double sigma_y = 3e-10;
    std::normal_distribution<double> n(0.0, sigma_y);
    const double tau0 = 0.1024;
    std::vector<double> x(1 << 15);
    double phase = 0.0;
    for (auto& v : x) {
        v = phase;
        phase += n(rng) * tau0;
    }
    for (int m : {1, 8, 64}) {
        const auto p = overlapping_adev(x, tau0, m);
        ASSERT_TRUE(p);
        EXPECT_NEAR(p->adev / (sigma_y / std::sqrt(m)), 1.0, 0.08) << "m=" << m;
    }
}

TEST(Allan, LinearDriftIsInvisibleAndInputsAreChecked) {
    std::vector<double> x;
    for (int i = 0; i < 100; ++i) x.push_back(1e-3 + 6e-6 * 0.1 * i);  // offset + 6 ppm
    const auto p = overlapping_adev(x, 0.1, 4);
    ASSERT_TRUE(p);
    EXPECT_LT(p->adev, 1e-15);
    EXPECT_FALSE(overlapping_adev(x, 0.1, 0));
    EXPECT_FALSE(overlapping_adev(x, 0.0, 1));
    EXPECT_FALSE(overlapping_adev(std::vector<double>(8, 0.0), 0.1, 4));
    const auto ladder = overlapping_adev_octaves(x, 0.1, 8);
    ASSERT_FALSE(ladder.empty());
    EXPECT_EQ(ladder.front().m, 1);
    for (std::size_t i = 1; i < ladder.size(); ++i) EXPECT_EQ(ladder[i].m, 2 * ladder[i - 1].m);
    EXPECT_GE(ladder.back().terms, 8u);
}

}  // namespace
