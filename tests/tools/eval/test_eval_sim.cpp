// The key check of issue 4: a GNSS-only simulated recording, evaluated, gives
// back the error statistics the simulator injected. The simulator makes each
// epoch's error the least-squares solution of per-satellite pseudorange errors
// of 1σ UERE (tools/sim/core_gnss.cpp), which is efficient: its horizontal RMSE
// is exactly the Cramér-Rao bound σ·HDOP, and the GST sigmas it writes are that
// covariance, so the engine's NEES/dof is 1 in expectation.
#include <gtest/gtest.h>

#include <cmath>

#include "eval_support.hpp"
#include "tools/eval/eval.hpp"
#include "tools/sim/simulate.hpp"

namespace seampos {
namespace {

// The sample statistics scatter with the number of independent samples. The
// per-satellite errors are Gauss-Markov with correlation time τ at 1 Hz, so a
// device's axis error has lag-k correlation a^k, a = exp(−1 s/τ); a squared
// error then correlates as a^2k, and N epochs hold N(1−a²)/(1+a²) independent
// squares (the variance-inflation sum of a^2k); devices are independent (their
// own random streams). The NEES whitens the two axes: two independent squares
// per epoch. The squared error e² + n² of an elliptical error counts as between
// one (a degenerate ellipse) and two (a circle): take one, the cautious end.
constexpr int kExtraPhones = 27;

double effective_squares(std::size_t epochs, double tau_s, double per_epoch) {
    const double a2 = std::exp(-2.0 / tau_s);
    return per_epoch * static_cast<double>(epochs) * (1.0 - a2) / (1.0 + a2);
}

TEST(EvalSim, GnssOpenSkyReproducesTheInjectedErrorStatistics) {
    sim::Scenario scenario = sim::load_scenario(sim::find_scenario("gnss-open-sky"));
    ASSERT_TRUE(scenario.gnss.zones.count("outdoor"));
    const double tau_s = scenario.gnss.zones.at("outdoor").tau_s;
    // More phones standing in the same open sky: each adds independent errors
    // (its own random stream), so the tolerances below shrink with sqrt(devices).
    const sim::DeviceSpec model = scenario.devices.front();
    for (int k = 0; k < kExtraPhones; ++k) {
        sim::DeviceSpec d = model;
        d.id = "extra" + std::to_string(k);
        d.bd_addr.clear();
        d.wifi_mac.clear();
        d.mono_start_ns = 0;
        d.motion.waypoints_m = {Eigen::Vector2d(3.0 * k, -2.0 * k)};
        scenario.devices.push_back(d);
    }
    test::EvalTempDir dir;
    const auto out = dir.path() / "rec";
    sim::simulate(scenario, {}, out);

    const auto e = eval::evaluate_recording(out, {});
    const auto& o = e["overall"];
    const std::size_t fixes = o["fixes"].get<std::size_t>();
    ASSERT_GT(fixes, 100u);
    EXPECT_EQ(o["crlb_fixes"].get<std::size_t>(), fixes);  // every open-sky fix has a bound
    EXPECT_DOUBLE_EQ(o["availability"].get<double>(), 1.0);
    EXPECT_EQ(e["by_device"].size(), scenario.devices.size());
    ASSERT_TRUE(e["by_zone"].contains("outdoor"));

    // MSE / bound² has relative std sqrt(2 / N_eff); the RMSE ratio half that.
    // 4σ: a false failure about once in 16 000 seeds.
    const double n_mse = effective_squares(fixes, tau_s, 1.0);
    const double n_nees = effective_squares(fixes, tau_s, 2.0);
    const double ratio_tol = 4.0 * 0.5 * std::sqrt(2.0 / n_mse);
    const double nees_tol = 4.0 * std::sqrt(2.0 / n_nees);
    const double ratio = o["crlb_ratio"].get<double>();
    const double nees_dof = o["nees_per_dof"].get<double>();
    EXPECT_NEAR(ratio, 1.0, ratio_tol) << "independent squares " << n_mse;
    EXPECT_NEAR(nees_dof, 1.0, nees_tol) << "independent squares " << n_nees;
    // The bound is σ·HDOP: 1.5 m UERE under a 10-satellite sky gives a metre or two.
    const double crlb = o["crlb_rmse_m"].get<double>();
    EXPECT_GT(crlb, 0.5 * scenario.gnss.zones.at("outdoor").uere_m);
    EXPECT_LT(crlb, 3.0 * scenario.gnss.zones.at("outdoor").uere_m);
    std::printf("gnss-open-sky: %zu fixes, rmse %.3f m, crlb %.3f m, ratio %.3f (tol %.3f), "
                "nees/dof %.3f (tol %.3f), %.0f device-s/s\n",
                fixes, o["rmse_m"].get<double>(), crlb, ratio, ratio_tol, nees_dof, nees_tol,
                e["run"]["device_seconds_per_s"].get<double>());
}

}  // namespace
}  // namespace seampos
