#include "engine/estimation/robust.hpp"

#include <cmath>

namespace seampos::engine {

double robust_weight(RobustLoss loss, double u, const RobustTuning& t) {
    const double a = std::abs(u);
    switch (loss) {
        case RobustLoss::None: return 1.0;
        case RobustLoss::Huber: return a <= t.huber_k ? 1.0 : t.huber_k / a;
        case RobustLoss::Cauchy: return 1.0 / (1.0 + (u / t.cauchy_c) * (u / t.cauchy_c));
    }
    return 1.0;
}

double robust_rho(RobustLoss loss, double u, const RobustTuning& t) {
    const double a = std::abs(u);
    switch (loss) {
        case RobustLoss::None: return 0.5 * u * u;
        case RobustLoss::Huber:
            return a <= t.huber_k ? 0.5 * u * u : t.huber_k * a - 0.5 * t.huber_k * t.huber_k;
        case RobustLoss::Cauchy:
            return 0.5 * t.cauchy_c * t.cauchy_c * std::log1p((u / t.cauchy_c) * (u / t.cauchy_c));
    }
    return 0.5 * u * u;
}

}  // namespace seampos::engine
