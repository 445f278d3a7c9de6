#include "engine/wifi/locate_common.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "engine/wifi/waploc.hpp"

namespace seampos::engine {

Eigen::Vector3d unit_from(const Eigen::Vector3d& ap, const Eigen::Vector3d& rx) {
    const Eigen::Vector3d d = rx - ap;
    const double n = d.norm();
    return n > 1e-9 ? Eigen::Vector3d(d / n) : Eigen::Vector3d::Zero();
}

Eigen::Matrix3d covariance_chol(const Eigen::Matrix3d& cov) {
    const Eigen::LLT<Eigen::Matrix3d> llt(cov);
    if (llt.info() == Eigen::Success) return llt.matrixL();
    return cov.diagonal().cwiseMax(0.0).cwiseSqrt().asDiagonal();
}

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

ReferenceLine reference_line(const std::vector<Eigen::Vector3d>& positions_m) {
    ReferenceLine line;
    if (positions_m.empty()) return line;
    for (const auto& p : positions_m) line.centre += p.head<2>();
    line.centre /= static_cast<double>(positions_m.size());
    Eigen::Matrix2d s = Eigen::Matrix2d::Zero();
    for (const auto& p : positions_m) {
        const Eigen::Vector2d d = p.head<2>() - line.centre;
        s += d * d.transpose();
    }
    s /= static_cast<double>(positions_m.size());
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(s);
    line.dir = es.eigenvectors().col(1);
    line.cross_spread_m = std::sqrt(std::max(es.eigenvalues()(0), 0.0));
    return line;
}

std::optional<std::size_t> hdop_replacement(std::vector<Eigen::Vector3d> positions_m,
                                            const Eigen::Vector3d& candidate_m,
                                            const std::optional<Eigen::Vector3d>& ap_guess_m) {
    if (positions_m.empty()) return std::nullopt;
    Eigen::Vector3d ap_m = Eigen::Vector3d::Zero();
    if (ap_guess_m) {
        ap_m = *ap_guess_m;
    } else {
        for (const auto& p : positions_m) ap_m += p;
        ap_m /= static_cast<double>(positions_m.size());
    }
    double best = waploc_hdop(positions_m, ap_m);
    std::optional<std::size_t> best_i;
    for (std::size_t i = 0; i < positions_m.size(); ++i) {
        const Eigen::Vector3d keep = positions_m[i];
        positions_m[i] = candidate_m;
        const double h = waploc_hdop(positions_m, ap_m);
        positions_m[i] = keep;
        if (h < best) {
            best = h;
            best_i = i;
        }
    }
    return best_i;
}

}  // namespace seampos::engine
