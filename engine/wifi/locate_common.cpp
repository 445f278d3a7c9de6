#include "engine/wifi/locate_common.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "engine/estimation/crlb.hpp"

namespace seampos::engine {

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

double waploc_hdop(const std::vector<Eigen::Vector3d>& references_m, const Eigen::Vector3d& ap_m) {
    if (references_m.size() < 3) return crlb::kUnbounded;
    const auto b = crlb::pseudorange_bound(references_m, ap_m,
                                           std::vector<double>(references_m.size(), 1.0), 2);
    return b.bounded ? b.horizontal_rmse_m : crlb::kUnbounded;
}

}  // namespace seampos::engine
