// Physical constants and unit conversions of the engine: the speed of light
// (defined once, in hal/units.hpp, which drivers share) and what timing is in
// range.
#pragma once

#include "hal/units.hpp"

namespace seampos::engine {

using hal::kSpeedOfLightMps;
inline constexpr double kMPerNs = kSpeedOfLightMps * 1e-9;  // range of 1 ns of timing
inline constexpr double kNsPerM = 1.0 / kMPerNs;            // timing of 1 m of range

}  // namespace seampos::engine
