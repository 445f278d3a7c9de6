// Portable deviates on top of random.hpp's streams. std::normal_distribution and
// std::uniform_real_distribution are left open by the standard (libstdc++ and
// libc++ give different numbers), so the simulator draws its own from
// mt19937_64's fixed output: same seed, same recording on every platform.
#pragma once

#include <cmath>
#include <numbers>

#include "tools/sim/random.hpp"

namespace seampos::sim {

// Uniform in [0, 1) with 53 random bits.
inline double uniform01(Rng& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

inline double uniform(Rng& rng, double lo, double hi) { return lo + (hi - lo) * uniform01(rng); }

// Standard normal by Box-Muller (one deviate per two draws; the pair's second is
// discarded so every deviate costs exactly two draws, which keeps streams aligned).
inline double standard_normal(Rng& rng) {
    const double u1 = (static_cast<double>(rng() >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
    const double u2 = uniform01(rng);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace seampos::sim
