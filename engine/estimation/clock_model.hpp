// The two-state oscillator model every clock filter shares (the device's
// monotonic → UTC mapper, each AP's clock sync): power-law noise coefficients
// and the offset/rate transition, measurement and process noise.
#pragma once

#include <Eigen/Core>

namespace seampos::engine {

// Power-law noise of the device oscillator, as the coefficients of the
// one-sided fractional-frequency spectrum S_y(f) = h0 + h_m2 / f^2.
// Defaults: a cheap uncompensated crystal (Allan deviation about 3e-10 at 1 s,
// random walk taking over after a few hundred seconds).
struct ClockNoise {
    double h0 = 2e-19;     // white frequency modulation: σ_y²(τ) = h0 / (2τ)
    double h_m2 = 2e-20;   // random-walk frequency modulation: σ_y²(τ) = (2π²/3)·h_m2·τ

    bool operator==(const ClockNoise&) const = default;
};

// The models, exposed so tests can check their Jacobians.
// State: x = [offset_ns, rate_ppb]; time step dt_s in seconds (1 ppb × 1 s = 1 ns).
namespace clock_model {
Eigen::Vector2d transition(const Eigen::Vector2d& x, double dt_s);
Eigen::Matrix2d transition_jacobian(double dt_s);
double measurement(const Eigen::Vector2d& x);  // the offset, which a PPS/NMEA time observes
Eigen::RowVector2d measurement_jacobian();
Eigen::Matrix2d process_noise(double dt_s, const ClockNoise& noise);  // [ns², ns·ppb; ·, ppb²]
}  // namespace clock_model

}  // namespace seampos::engine
