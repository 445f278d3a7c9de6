// A receiver's GNSS epoch as a Fix: its position in the local frame and the
// ENU covariance built from GST, or DOP × UERE when the receiver sends none.
// Choosing between this and the other modules' candidates is the arbiter's
// job (engine/core/arbiter.hpp).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>

#include "engine/core/fix.hpp"
#include "engine/core/frame.hpp"
#include "hal/measurement.hpp"

namespace seampos::engine {

// How a GNSS fix's covariance is built when the receiver sends no GST:
// each horizontal axis gets variance HDOP^2 * UERE^2 / 2 (docs/engine.md).
struct GnssErrorModel {
    double uere_m = 4.0;            // user-equivalent range error, autonomous fix (1 sigma)
    double uere_dgps_m = 1.5;       // with differential corrections (GGA quality 2, 4, 5)
    double default_hdop = 2.0;      // when a fix arrives with no DOP at all
    double vdop_over_hdop = 1.7;    // when only HDOP is known

    bool operator==(const GnssErrorModel&) const = default;
};

// The covariance (ENU, m^2) of a receiver fix per the model above.
Eigen::Matrix3d gnss_covariance(const hal::GnssFix& g, const GnssErrorModel& model);

class GnssFixBuilder {
public:
    explicit GnssFixBuilder(GnssErrorModel model) : model_(model) {}
    // A fix for this GNSS epoch, or nothing when it carries no position.
    std::optional<Fix> from_gnss(const hal::GnssFix& g, const LocalFrame& frame) const;

private:
    GnssErrorModel model_;
};

}  // namespace seampos::engine
