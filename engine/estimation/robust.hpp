// Robust losses of the IRLS solves (engine/estimation/least_squares.hpp): a
// residual u normalised by its σ is weighted by ψ(u)/u and costs ρ(u).
#pragma once

#include <cstdint>

namespace seampos::engine {

enum class RobustLoss : std::uint8_t { None, Huber, Cauchy };

// Tuning of the robust losses, in σ of the normalised residual.
struct RobustTuning {
    double huber_k = 1.345;   // 95 % efficiency under Gaussian noise
    double cauchy_c = 2.3849; // 95 % efficiency under Gaussian noise

    bool operator==(const RobustTuning&) const = default;
};

// IRLS weight ψ(u)/u and loss ρ(u) of a normalised residual u = r/σ.
double robust_weight(RobustLoss loss, double u, const RobustTuning& t);
double robust_rho(RobustLoss loss, double u, const RobustTuning& t);

}  // namespace seampos::engine
