#include "engine/estimation/clock_model.hpp"

#include <cmath>
#include <numbers>

namespace seampos::engine {

namespace clock_model {

Eigen::Vector2d transition(const Eigen::Vector2d& x, double dt_s) {
    return {x(0) + x(1) * dt_s, x(1)};
}

Eigen::Matrix2d transition_jacobian(double dt_s) {
    Eigen::Matrix2d f;
    f << 1.0, dt_s, 0.0, 1.0;
    return f;
}

double measurement(const Eigen::Vector2d& x) { return x(0); }

Eigen::RowVector2d measurement_jacobian() { return {1.0, 0.0}; }

// Integrated two-state clock noise: white FM diffuses the phase (q1 = h0/2),
// random-walk FM diffuses the frequency (q2 = 2π²·h_-2). 1e18 converts s² to
// ns² and (fractional frequency)² to ppb².
Eigen::Matrix2d process_noise(double dt_s, const ClockNoise& noise) {
    const double tau = std::abs(dt_s);
    const double q1 = noise.h0 / 2.0;
    const double q2 = 2.0 * std::numbers::pi * std::numbers::pi * noise.h_m2;
    Eigen::Matrix2d q;
    q << q1 * tau + q2 * tau * tau * tau / 3.0, q2 * tau * tau / 2.0,
        q2 * tau * tau / 2.0, q2 * tau;
    return q * 1e18;
}

}  // namespace clock_model

}  // namespace seampos::engine
