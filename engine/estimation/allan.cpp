#include "engine/estimation/allan.hpp"

#include <cmath>

namespace seampos::engine::allan {

std::optional<AdevPoint> overlapping_adev(std::span<const double> phase_s, double tau0_s, int m) {
    if (m < 1 || !(tau0_s > 0.0)) return std::nullopt;
    const auto mm = static_cast<std::size_t>(m);
    if (phase_s.size() < 2 * mm + 1) return std::nullopt;
    const std::size_t terms = phase_s.size() - 2 * mm;
    double sum = 0.0;
    for (std::size_t i = 0; i < terms; ++i) {
        const double d2 = phase_s[i + 2 * mm] - 2.0 * phase_s[i + mm] + phase_s[i];
        sum += d2 * d2;
    }
    const double tau_s = static_cast<double>(m) * tau0_s;
    const double avar = sum / (2.0 * tau_s * tau_s * static_cast<double>(terms));
    return AdevPoint{m, tau_s, std::sqrt(avar), terms};
}

std::vector<AdevPoint> overlapping_adev_octaves(std::span<const double> phase_s, double tau0_s,
                                                std::size_t min_terms) {
    std::vector<AdevPoint> out;
    for (int m = 1; phase_s.size() >= 2 * static_cast<std::size_t>(m) + min_terms; m *= 2) {
        if (auto p = overlapping_adev(phase_s, tau0_s, m)) out.push_back(*p);
    }
    return out;
}

}  // namespace seampos::engine::allan
