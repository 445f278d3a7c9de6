#include <gtest/gtest.h>

#include "engine/core/frame.hpp"

using seampos::engine::Geodetic;
using seampos::engine::LocalFrame;

TEST(LocalFrame, OriginMapsToZero) {
    const LocalFrame frame({51.998, -0.999, 120.0});
    const Eigen::Vector3d enu = frame.to_enu({51.998, -0.999, 120.0});
    EXPECT_NEAR(enu.norm(), 0.0, 1e-9);
}

TEST(LocalFrame, SmallOffsetsMatchSphericalApproximation) {
    const LocalFrame frame({45.0, 10.0, 0.0});
    // 1e-4 degrees of latitude is about 11.1 m north; of longitude about 7.9 m east at 45 deg.
    const Eigen::Vector3d north = frame.to_enu({45.0001, 10.0, 0.0});
    const Eigen::Vector3d east = frame.to_enu({45.0, 10.0001, 0.0});
    EXPECT_NEAR(north.y(), 11.11, 0.02);
    EXPECT_NEAR(north.x(), 0.0, 1e-6);
    EXPECT_NEAR(east.x(), 7.88, 0.02);
    EXPECT_NEAR(east.y(), 0.0, 1e-3);
}

TEST(LocalFrame, RoundTripIsExactToMicrometres) {
    const LocalFrame frame({-33.9, 151.2, 40.0});
    const Eigen::Vector3d p(1234.5, -987.25, 12.5);
    const Geodetic g = frame.to_geodetic(p);
    EXPECT_LT((frame.to_enu(g) - p).norm(), 1e-6);
}
