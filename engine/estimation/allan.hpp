// Overlapping Allan deviation of phase data (IEEE 1139; Riley, NIST SP 1065 §5.2.4).
// Pure functions: evenly spaced phase samples in, σ_y(τ) out. Used for the
// per-AP clock report of engine/sync (docs/sync.md).
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

namespace seampos::engine::allan {

struct AdevPoint {
    int m = 1;                 // averaging factor: τ = m·τ0
    double tau_s = 0.0;
    double adev = 0.0;         // σ_y(τ), dimensionless fractional frequency
    std::size_t terms = 0;     // second differences summed (N − 2m)
};

// σ_y²(mτ0) = Σ_{i=0}^{N−2m−1} (x_{i+2m} − 2x_{i+m} + x_i)² / (2 m² τ0² (N − 2m)),
// x in seconds. Empty when m < 1, τ0 ≤ 0 or fewer than 2m + 1 samples.
std::optional<AdevPoint> overlapping_adev(std::span<const double> phase_s, double tau0_s, int m);

// The octave ladder m = 1, 2, 4, ... while at least `min_terms` second
// differences remain (fewer make the estimate too noisy to report).
std::vector<AdevPoint> overlapping_adev_octaves(std::span<const double> phase_s, double tau0_s,
                                                std::size_t min_terms = 8);

}  // namespace seampos::engine::allan
