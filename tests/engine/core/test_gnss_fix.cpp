#include <gtest/gtest.h>

#include <cmath>

#include "engine/core/gnss_fix.hpp"

using namespace seampos;
using engine::GnssErrorModel;

namespace {

hal::GnssFix fix3d() {
    hal::GnssFix g;
    g.device = "dev0";
    g.t_rx = hal::mono_from_ns(5'000'000'000);
    g.mode = hal::FixMode::Fix3D;
    g.quality = hal::GnssQuality::Autonomous;
    g.lat_deg = 52.0;
    g.lon_deg = -1.0;
    g.alt_msl_m = 100.0;
    g.geoid_sep_m = 47.0;
    return g;
}

}  // namespace

TEST(GnssCovariance, FromHdopAndUere) {
    auto g = fix3d();
    g.hdop = 1.5;
    g.vdop = 2.0;
    const GnssErrorModel model;
    const Eigen::Matrix3d c = engine::gnss_covariance(g, model);
    EXPECT_NEAR(c(0, 0) + c(1, 1), 1.5 * 1.5 * model.uere_m * model.uere_m, 1e-9);
    EXPECT_NEAR(c(0, 0), c(1, 1), 1e-12);
    EXPECT_NEAR(std::sqrt(c(2, 2)), 2.0 * model.uere_m, 1e-9);
}

TEST(GnssCovariance, DifferentialUsesSmallerUere) {
    auto g = fix3d();
    g.hdop = 1.0;
    const GnssErrorModel model;
    const double autonomous = engine::gnss_covariance(g, model)(0, 0);
    g.quality = hal::GnssQuality::Differential;
    const double dgps = engine::gnss_covariance(g, model)(0, 0);
    EXPECT_NEAR(autonomous / dgps, std::pow(model.uere_m / model.uere_dgps_m, 2), 1e-9);
}

TEST(GnssCovariance, GstEllipseRotatesIntoEnu) {
    auto g = fix3d();
    g.hdop = 9.0;  // must be ignored when GST is present
    hal::GnssErrorStats e;
    e.std_major_m = 4.0;
    e.std_minor_m = 1.0;
    e.major_orientation_deg = 90.0;  // major axis pointing east
    e.std_lat_m = 1.0;
    e.std_lon_m = 4.0;
    e.std_alt_m = 3.0;
    g.errors = e;
    const Eigen::Matrix3d c = engine::gnss_covariance(g, GnssErrorModel{});
    EXPECT_NEAR(c(0, 0), 16.0, 1e-9);
    EXPECT_NEAR(c(1, 1), 1.0, 1e-9);
    EXPECT_NEAR(c(0, 1), 0.0, 1e-9);
    EXPECT_NEAR(c(2, 2), 9.0, 1e-9);

    e.major_orientation_deg = 45.0;  // north-east: positive east/north correlation
    g.errors = e;
    const Eigen::Matrix3d r = engine::gnss_covariance(g, GnssErrorModel{});
    EXPECT_NEAR(r(0, 1), (16.0 - 1.0) / 2.0, 1e-9);
    EXPECT_NEAR(r(0, 0), 8.5, 1e-9);
}

TEST(GnssCovariance, GstWithoutEllipseUsesLatLonSigmas) {
    auto g = fix3d();
    hal::GnssErrorStats e;
    e.std_lat_m = 2.0;
    e.std_lon_m = 3.0;
    e.std_major_m = 0.0;  // receivers send 0 for "unknown"
    g.errors = e;
    const Eigen::Matrix3d c = engine::gnss_covariance(g, GnssErrorModel{});
    EXPECT_NEAR(c(0, 0), 9.0, 1e-12);
    EXPECT_NEAR(c(1, 1), 4.0, 1e-12);
}

TEST(GnssFixBuilder, NoFixGivesNothing) {
    const engine::GnssFixBuilder arbiter{GnssErrorModel{}};
    const engine::LocalFrame frame({52.0, -1.0, 147.0});
    auto g = fix3d();
    g.mode = hal::FixMode::NoFix;
    EXPECT_FALSE(arbiter.from_gnss(g, frame));
    g = fix3d();
    g.lat_deg.reset();
    EXPECT_FALSE(arbiter.from_gnss(g, frame));
}

TEST(GnssFixBuilder, FixCarriesPositionHeightAndSource) {
    const engine::GnssFixBuilder arbiter{GnssErrorModel{}};
    const engine::LocalFrame frame({52.0, -1.0, 147.0});
    auto g = fix3d();
    g.lat_deg = 52.0001;
    const auto fix = arbiter.from_gnss(g, frame);
    ASSERT_TRUE(fix);
    EXPECT_EQ(fix->source, engine::FixSource::Gnss);
    ASSERT_TRUE(fix->alt_hae_m);
    EXPECT_DOUBLE_EQ(*fix->alt_hae_m, 147.0);
    EXPECT_NEAR(fix->enu_m.y(), 11.13, 0.02);
    EXPECT_NEAR(fix->enu_m.z(), 0.0, 1e-3);
    EXPECT_EQ(fix->status, 1);
}

TEST(GnssFixBuilder, TwoDimensionalFixHasLooseHeight) {
    const engine::GnssFixBuilder arbiter{GnssErrorModel{}};
    const engine::LocalFrame frame({52.0, -1.0, 147.0});
    auto g = fix3d();
    g.mode = hal::FixMode::Fix2D;
    g.alt_msl_m.reset();
    const auto fix = arbiter.from_gnss(g, frame);
    ASSERT_TRUE(fix);
    EXPECT_NEAR(fix->enu_m.z(), 0.0, 1e-3);
    EXPECT_GE(std::sqrt(fix->cov_enu_m2(2, 2)), 50.0);
}
