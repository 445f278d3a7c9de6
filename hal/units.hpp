// Physical constants every layer shares (drivers, engine, simulator, eval).
// Constants only: hal does no computation. The engine's derived conversions
// (metres per nanosecond, ...) are in engine/estimation/constants.hpp.
#pragma once

namespace seampos::hal {

// Exact by the SI definition of the metre.
inline constexpr double kSpeedOfLightMps = 299'792'458.0;

}  // namespace seampos::hal
