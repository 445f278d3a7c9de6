// Accuracy figures on constructed fixes with known answers (tools/eval/eval_metrics).
#include <gtest/gtest.h>

#include <cmath>

#include "tools/eval/eval_metrics.hpp"

namespace seampos::eval {
namespace {

constexpr std::int64_t kS = 1'000'000'000;

ScoredFix fix_at(const std::string& device, std::int64_t t_s, double error_m) {
    ScoredFix f;
    f.device = device;
    f.t_ns = t_s * kS;
    f.source = "gnss";
    f.error_east_m = error_m;
    f.error_m = error_m;
    return f;
}

std::vector<const ScoredFix*> ptrs(const std::vector<ScoredFix>& v) {
    std::vector<const ScoredFix*> out;
    for (const auto& x : v) out.push_back(&x);
    return out;
}
std::vector<const GridEpoch*> ptrs(const std::vector<GridEpoch>& v) {
    std::vector<const GridEpoch*> out;
    for (const auto& x : v) out.push_back(&x);
    return out;
}

TEST(Percentile, InterpolatesBetweenOrderStatistics) {
    EXPECT_FALSE(percentile({}, 0.5).has_value());
    EXPECT_DOUBLE_EQ(*percentile({3.0}, 0.95), 3.0);
    EXPECT_DOUBLE_EQ(*percentile({4, 1, 3, 2}, 0.5), 2.5);
    // 0.95 * (5 − 1) = 3.8 → 4 + 0.8 * (10 − 4)
    EXPECT_DOUBLE_EQ(*percentile({1, 2, 3, 4, 10}, 0.95), 4.0 + 0.8 * 6.0);
    EXPECT_DOUBLE_EQ(*percentile({1, 2, 3, 4, 10}, 0.0), 1.0);
    EXPECT_DOUBLE_EQ(*percentile({1, 2, 3, 4, 10}, 1.0), 10.0);
}

TEST(Metrics, ErrorFiguresOfKnownDistances) {
    // Errors 1..4 m: RMSE sqrt(30/4), mean 2.5, sample std sqrt(5/3).
    std::vector<ScoredFix> f;
    for (int i = 1; i <= 4; ++i) f.push_back(fix_at("a", i, i));
    const auto m = compute_metrics(ptrs(f), {}, kS);
    EXPECT_EQ(m.fixes, 4u);
    EXPECT_NEAR(*m.rmse_m, std::sqrt(7.5), 1e-12);
    EXPECT_NEAR(*m.mean_m, 2.5, 1e-12);
    EXPECT_NEAR(*m.std_m, std::sqrt(5.0 / 3.0), 1e-12);
    EXPECT_NEAR(*m.cep50_m, 2.5, 1e-12);
    EXPECT_NEAR(*m.cep95_m, 3.85, 1e-12);
    EXPECT_FALSE(m.crlb_rmse_m.has_value());
    EXPECT_FALSE(m.nees.has_value());
    EXPECT_FALSE(m.availability.has_value());
}

TEST(Metrics, NoFixesLeaveFiguresEmptyAndAvailabilityZero) {
    std::vector<GridEpoch> e{{"a", 0, "outdoor"}, {"a", kS, "outdoor"}};
    const auto m = compute_metrics({}, ptrs(e), kS);
    EXPECT_FALSE(m.rmse_m.has_value());
    EXPECT_DOUBLE_EQ(*m.availability, 0.0);
    EXPECT_FALSE(m.ttff_s.has_value());
    const auto j = to_json(m);
    EXPECT_TRUE(j["rmse_m"].is_null());
    EXPECT_EQ(j["epochs"], 2);
}

TEST(Metrics, AvailabilityCountsEpochsWithAFixWithinHalfAPeriod) {
    std::vector<GridEpoch> e;
    for (int k = 0; k < 10; ++k) e.push_back({"a", k * kS, "outdoor"});
    std::vector<ScoredFix> f;
    // Fixes at 3.0, 4.4 (covers epoch 4), 5.6 (covers 6: in [5.5, 6.5)), 7.5 (covers 8? no: [7.5, 8.5) yes).
    for (double t : {3.0, 4.4, 5.6, 7.5}) {
        auto x = fix_at("a", 0, 1.0);
        x.t_ns = static_cast<std::int64_t>(t * 1e9);
        f.push_back(x);
    }
    const auto m = compute_metrics(ptrs(f), ptrs(e), kS);
    EXPECT_EQ(m.covered, 4u);
    EXPECT_DOUBLE_EQ(*m.availability, 0.4);
    EXPECT_NEAR(*m.ttff_s, 3.0, 1e-9);
}

TEST(Metrics, TtffIsTheMeanOverDevicesAndFixesOfOtherDevicesDoNotCover) {
    std::vector<GridEpoch> e;
    for (int k = 0; k < 10; ++k) {
        e.push_back({"a", k * kS, "outdoor"});
        e.push_back({"b", k * kS, "outdoor"});
    }
    std::vector<ScoredFix> f{fix_at("a", 2, 1), fix_at("a", 3, 1), fix_at("b", 6, 1)};
    const auto m = compute_metrics(ptrs(f), ptrs(e), kS);
    EXPECT_EQ(m.covered, 3u);
    EXPECT_DOUBLE_EQ(*m.availability, 3.0 / 20.0);
    EXPECT_NEAR(*m.ttff_s, (2.0 + 6.0) / 2.0, 1e-9);
}

TEST(Metrics, BoundRatioAndNeesUseOnlyFixesThatHaveThem) {
    std::vector<ScoredFix> f{fix_at("a", 1, 2.0), fix_at("a", 2, 4.0), fix_at("a", 3, 100.0)};
    f[0].crlb_m = 1.0;
    f[1].crlb_m = 1.0;
    f[0].nees = 1.0;
    f[1].nees = 3.0;
    f[2].nees = 8.0;
    const auto m = compute_metrics(ptrs(f), {}, kS);
    EXPECT_EQ(m.crlb_fixes, 2u);
    EXPECT_NEAR(*m.crlb_rmse_m, 1.0, 1e-12);
    EXPECT_NEAR(*m.crlb_ratio, std::sqrt((4.0 + 16.0) / 2.0), 1e-12);
    EXPECT_EQ(m.nees_fixes, 3u);
    EXPECT_NEAR(*m.nees, 4.0, 1e-12);
    EXPECT_NEAR(*m.nees_per_dof, 2.0, 1e-12);
}

}  // namespace
}  // namespace seampos::eval
